// End-to-end checks of the `granlift` executable: bad input gives a message naming the key or
// line and exit status 2; a good run writes its outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string output;
};

Result run_granlift(const std::string &args) {
  const std::string cmd = std::string(GRANLIFT_BINARY) + " " + args + " 2>&1";
  FILE *pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int st = pclose(pipe);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

// The same, for a shell command line (its own redirections and limits).
Result run_granlift_sh(const std::string &command) {
  const std::string cmd = "(" + command + ") 2>&1";
  FILE *pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), pipe))
    out.append(buf.data(), n);
  const int st = pclose(pipe);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

class CliTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("granlift_cli_" + std::to_string(std::random_device{}()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    // Two grains resting side by side on the bottom wall.
    write("state.csv", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
                       "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n"
                       "2,0.006,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n");
  }
  void TearDown() override { fs::remove_all(dir); }
  void write(const std::string &name, const std::string &text) {
    std::ofstream(dir / name) << text;
  }
  std::string config(const std::string &extra = "") const {
    return "[domain]\nx = [0.0, 0.012]\ny = [0.0, 0.012]\nz = [0.0, 0.012]\n"
           "[time]\ndt = 1e-5\nsteps = 200\n"
           "[particles]\nfile = \"state.csv\"\n"
           "[bottom_wall]\nz = 0.0\n"
           "[output]\nseries_every = 50\n" +
           extra;
  }
  fs::path dir;
};

std::string read(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST_F(CliTest, GoodRunWritesSeriesFinalStateAndResolvedConfig) {
  write("run.toml", config());
  const Result r =
      run_granlift("run " + (dir / "run.toml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string series = read(dir / "out" / "series.csv");
  EXPECT_EQ(series.substr(0, series.find('\n')),
            "step,time_s,kinetic_J,rotational_J,contacts,cylinder_fx_N,cylinder_fy_N,"
            "cylinder_fz_N,bottom_fx_N,bottom_fz_N");
  // Header, step 0, then every 50 steps up to 200.
  EXPECT_EQ(std::count(series.begin(), series.end(), '\n'), 6);
  const std::string state = read(dir / "out" / "final_state.csv");
  EXPECT_EQ(state.substr(0, state.find('\n')), "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density");
  EXPECT_EQ(std::count(state.begin(), state.end(), '\n'), 3);
  EXPECT_NE(read(dir / "out" / "config.resolved.toml").find("steps = 200"), std::string::npos);
}

TEST_F(CliTest, OverrideChangesTheRun) {
  write("run.toml", config());
  const Result r = run_granlift("run " + (dir / "run.toml").string() + " --out " +
                                (dir / "out").string() + " --set time.steps=100");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string series = read(dir / "out" / "series.csv");
  EXPECT_EQ(std::count(series.begin(), series.end(), '\n'), 4);
}

TEST_F(CliTest, UnknownKeyIsNamedWithSuggestion) {
  write("run.toml", config("[cylinder]\ncenter = [0.006, 0.006]\ndiametre = 0.005\n"));
  const Result r = run_granlift("run " + (dir / "run.toml").string() + " --out " +
                                (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("cylinder.diametre"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cylinder.diameter"), std::string::npos) << r.output;
}

TEST_F(CliTest, UnsafeTimeStepIsRefused) {
  write("run.toml", config());
  const Result r = run_granlift("run " + (dir / "run.toml").string() + " --set time.dt=1e-4");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("time.dt"), std::string::npos) << r.output;
}

TEST_F(CliTest, MissingColumnIsNamed) {
  write("state.csv", "id,x,y,z,vx,vy,vz,wx,wy,diameter,density\n"
                     "1,0.004,0.006,0.00075,0,0,0,0,0,0.0015,2500\n");
  write("run.toml", config());
  const Result r = run_granlift("run " + (dir / "run.toml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("wz"), std::string::npos) << r.output;
}

TEST_F(CliTest, NaNIsNamedWithItsLine) {
  write("state.csv", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
                     "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n"
                     "2,0.006,nan,0.00075,0,0,0,0,0,0,0.0015,2500\n");
  write("run.toml", config());
  const Result r = run_granlift("run " + (dir / "run.toml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("state.csv:3"), std::string::npos) << r.output;
}

TEST_F(CliTest, ParticleOutsideTheBoxIsNamed) {
  write("state.csv", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
                     "41,0.004,0.006,0.02,0,0,0,0,0,0,0.0015,2500\n");
  write("run.toml", config());
  const Result r = run_granlift("run " + (dir / "run.toml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("41"), std::string::npos) << r.output;
}

// Bad input of every kind: one line naming the key, value or line, and exit status 2.
TEST_F(CliTest, BadInputGivesOneLineNamingItAndStatus2) {
  const std::string good_state = "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
                                 "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n"
                                 "2,0.006,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n";
  const std::vector<std::array<std::string, 3>> bad = {
      // {config, state CSV, part of the message}
      {"[domain]\nx = [0.0, 0.012]\ny = [0.0, 0.012]\nz = [0.0, 0.012]\n[time]\nsteps = 1\n",
       good_state, "missing required section [particles]"},
      {config("[gravity]\ng = \"down\"\n"), good_state,
       "'gravity.g' must be an array of 3 numbers [gx, gy, gz], got string \"down\""},
      {config("[cylinder]\ncenter = [0.006]\ndiameter = 0.004\n"), good_state,
       "'cylinder.center' must be an array of 2 numbers"},
      {config("[cylinder]\ncenter = [0.006, 0.001]\ndiameter = 0.004\n"), good_state,
       "'cylinder' of diameter 0.004 at z = 0.001 reaches outside the domain z range"},
      {config("[material]\ndiameter = -0.0015\n"), good_state,
       "'material.diameter' must be > 0, got -0.0015"},
      {config(),
       "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
       "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n"
       "1,0.008,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n",
       "state.csv:3: duplicate id 1 (first on line 2)"},
      {config(),
       "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
       "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n"
       "2,0.0045,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n",
       "particles id 1 and id 2 overlap by 0.667 of the smaller diameter"},
      {config(),
       "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
       "1,0.004,0.006,0.00075,0,0,0,0,0,0,1.5,2500\n",
       "particle id 1 (diameter 1.5 m) overlaps its own periodic image"}, // mm, not m
  };
  for (const auto &[cfg, state, expected] : bad) {
    SCOPED_TRACE(expected);
    write("run.toml", cfg);
    write("state.csv", state);
    const Result r =
        run_granlift("run " + (dir / "run.toml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_EQ(r.output.rfind("granlift: error: ", 0), 0u) << r.output;
  }
}

// Command-line values out of range are refused with the option named, status 2, before anything
// runs: a negative thread count is not taken for the default.
TEST_F(CliTest, OutOfRangeOptionsAreNamedWithStatus2) {
  write("run.toml", config());
  write("state.csv", "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n"
                     "1,0.004,0.006,0.00075,0,0,0,0,0,0,0.0015,2500\n");
  for (const std::string &args :
       {"run " + (dir / "run.toml").string() + " --threads -1 --out " + (dir / "o1").string(),
        std::string("bench --threads -2 --steps 10"), std::string("--threads -1 bench --steps 10"),
        std::string("bench --threads 5000 --steps 10"), std::string("bench --steps 0")}) {
    SCOPED_TRACE(args);
    const Result r = run_granlift(args);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(args.find("threads") != std::string::npos ? "--threads" : "--steps"),
              std::string::npos)
        << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "o1"));
  const Result rolling = run_granlift("bench --steps 10 --rolling-friction 2");
  EXPECT_EQ(rolling.status, 2) << rolling.output;
  EXPECT_NE(rolling.output.find("--rolling-friction"), std::string::npos) << rolling.output;
  for (const std::string &args :
       {std::string("bench --steps 10 --size-std 0.3"), std::string("bench-bed --size-std -0.1"),
        "bench --steps 10 --size-std 0.05 --state " + (dir / "state.csv").string()}) {
    SCOPED_TRACE(args);
    const Result sizes = run_granlift(args);
    EXPECT_EQ(sizes.status, 2) << sizes.output;
    EXPECT_NE(sizes.output.find("--size-std"), std::string::npos) << sizes.output;
  }
}

TEST_F(CliTest, UnusableOutputFolderIsStatus2NamingIt) {
  write("run.toml", config());
  write("taken", "a file, not a folder");
  Result r = run_granlift("run " + (dir / "run.toml").string() + " --out " +
                          (dir / "taken" / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("cannot create output folder '" + (dir / "taken" / "out").string()),
            std::string::npos)
      << r.output;
  if (fs::is_directory("/proc/self")) { // a folder that exists but takes no files, even for root
    r = run_granlift("run " + (dir / "run.toml").string() + " --out /proc");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("output folder '/proc' is not writable"), std::string::npos)
        << r.output;
  }
}

// A file-size limit (ulimit -f, SIGXFSZ ignored) fails write() with EFBIG, the way a full disk
// fails it with ENOSPC: a non-zero status, one line naming the file and the reason, no
// temporary file left behind.
TEST_F(CliTest, AFailedWriteOfAnOutputIsNamedAndLeavesNoPartialFile) {
  write("run.toml", config());
  const fs::path out = dir / "out";
  const std::string cmd = "trap '' XFSZ; ulimit -f 8; exec " + std::string(GRANLIFT_BINARY) +
                          " run " + (dir / "run.toml").string() + " --out " + out.string() +
                          " --set time.steps=20000 --set output.series_every=1";
  const Result r = run_granlift_sh(cmd);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.status, 2) << r.output; // not an input error
  EXPECT_NE(r.output.find("cannot write '" + (out / "series.csv").string() +
                          "': write failed: File too large"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(out / "config.resolved.toml"));
  EXPECT_FALSE(fs::exists(out / "series.csv"));
  for (const auto &e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(CliTest, CheckPrintsTableOne) {
  const Result r = run_granlift("check");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char *s : {"k*n", "k*t", "g*n", "g*t", "80940", "114467", "Rayleigh", "beta"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}

// `bench --scale`: a row per size from about 2,000 to 194,000 grains, each with its cost, the
// range of its rounds and its mean contacts per grain (a bed of spheres: between 0 and 12; the
// full-depth beds hold about 5), then the ratio of the largest to the smallest cost, of the
// medians and of each round (which lies between 1 and the widest ratio the ranges allow).
TEST_F(CliTest, BenchScaleGivesEverySizeWithItsContacts) {
  const Result r = run_granlift("bench --scale --steps 1 --rounds 2 --threads 1");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  std::vector<long> sizes;
  double fastest = 1e300, slowest = 0;  // over every round of every size
  std::vector<double> by_round;
  bool ratio = false;
  while (std::getline(lines, line)) {
    std::istringstream row(line);
    long particles = 0, steps = 0;
    double rate = 0, ns = 0, rss = 0, contacts = -1;
    std::string range;
    if (row >> particles >> steps >> rate >> ns >> range >> rss >> contacts) {
      sizes.push_back(particles);
      EXPECT_GT(ns, 0.0) << line;
      EXPECT_GT(contacts, 0.0) << line;
      EXPECT_LT(contacts, 12.0) << line;
      if (particles >= 16000)  // the whole bench bed and its tilings
        EXPECT_NEAR(contacts, 5.0, 0.5) << line;
      const std::size_t dash = range.find('-');
      ASSERT_NE(dash, std::string::npos) << line;
      fastest = std::min(fastest, std::stod(range.substr(0, dash)));
      slowest = std::max(slowest, std::stod(range.substr(dash + 1)));
    }
    if (line.find("largest / smallest cost per particle-step") != std::string::npos) {
      ratio = true;
      const std::size_t at = line.find("by round: ");
      ASSERT_NE(at, std::string::npos) << line;
      std::istringstream values(line.substr(at + 10));
      double v = 0;
      char comma = 0;
      while (values >> v) {
        by_round.push_back(v);
        values >> comma;
      }
    }
  }
  ASSERT_EQ(sizes.size(), 8u) << r.output;
  EXPECT_LT(sizes.front(), 2500);
  EXPECT_GT(sizes.back(), 190000);
  EXPECT_TRUE(ratio) << r.output;
  ASSERT_EQ(by_round.size(), 2u) << r.output;
  for (double v : by_round) {
    EXPECT_GE(v, 1.0) << r.output;
    EXPECT_LE(v, slowest / fastest * 1.01) << r.output;  // the printed digits
  }
}

} // namespace
