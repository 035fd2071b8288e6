// End-to-end checks of the `granlift` executable: bad input gives a message naming the key or
// line and exit status 2; a good run writes its outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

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
           "[output]\nevery = 50\n" +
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

TEST_F(CliTest, CheckPrintsTableOne) {
  const Result r = run_granlift("check");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char *s : {"k*n", "k*t", "g*n", "g*t", "80940", "114467", "Rayleigh", "beta"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}

} // namespace
