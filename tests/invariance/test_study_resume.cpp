// A study run killed (SIGKILL at a random moment, SIGTERM during the drive) and resumed with
// --resume gives bitwise the final_state.csv, forces.csv, series.csv, stress_angular.csv,
// fields sums and summary.json (but for its wall-clock and thread entries) of the run that was
// never stopped. Runs the granlift binary as a user would. Tiny box: about 550 grains, 44,000
// steps, a few seconds on one core per run.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "invariance/process_util.hpp"

namespace {

namespace fs = std::filesystem;
using namespace granlift::test;

// The tiny study of the tests, with a checkpoint every 700 steps (set in args()).
const char *const kConfig = GRANLIFT_SOURCE_DIR "/tests/data/tiny_lid_study.toml";

class StudyResume : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("granlift_resume_" + std::to_string(::getpid()) + "_" +
                                       std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    config = kConfig;
  }
  void TearDown() override {
    if (!HasFailure())
      fs::remove_all(dir);
    else
      std::fprintf(stderr, "run folders kept in %s\n", dir.c_str());
  }
  std::vector<std::string> args(const fs::path &out, std::vector<std::string> extra = {}) const {
    std::vector<std::string> a = {"run",        config.string(),       "--out",
                                  out.string(), "--threads",           "1",
                                  "--set",      "checkpoint.every=700"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  fs::path dir, config;
};


TEST_F(StudyResume, KilledAndResumedRunIsBitwiseTheUninterruptedRun) {
  const fs::path straight = dir / "straight", broken = dir / "broken";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(args(straight), dir / "straight.log"), 0) << read(dir / "straight.log");
  const double straight_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(fs::exists(straight / "checkpoint.h5")) << "removed at the end (keep = false)";

  // 1. SIGKILL at a random moment after the first checkpoint (within the first 60 % of the
  // straight run's time; tried again, sooner, if the run was faster and had finished).
  const unsigned seed = std::random_device{}();
  std::mt19937 rng(seed);
  double fraction = std::uniform_real_distribution<double>(0.0, 0.6)(rng);
  const fs::path log = dir / "broken.log";
  bool killed = false;
  for (int attempt = 0; attempt < 4 && !killed; ++attempt, fraction *= 0.3) {
    SCOPED_TRACE("kill after " + std::to_string(fraction) + " of the run time (seed " +
                 std::to_string(seed) + ")");
    fs::remove_all(broken);
    pid_t pid = spawn(args(broken), log);
    ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(broken / "checkpoint.h5"); })) << read(log);
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * straight_s));
    killed = running(pid);
    if (killed)
      kill(pid, SIGKILL);
    const int rc = wait_for(pid);
    if (killed)
      EXPECT_EQ(rc, 128 + SIGKILL);
  }
  ASSERT_TRUE(killed) << "every run finished before its kill";

  // 2. Resume, then SIGTERM once the drive has begun: a checkpoint, exit status 143.
  pid_t pid = spawn(args(broken, {"--resume"}), log);
  const auto in_drive = [&] {
    const std::string t = read(broken / "log.txt");
    const auto resumed = t.rfind("resumed from"), drive = t.rfind("\ndrive:");
    return resumed != std::string::npos && drive != std::string::npos && drive > resumed;
  };
  if (wait_until(pid, in_drive)) {
    kill(pid, SIGTERM);
    EXPECT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
    EXPECT_NE(read(broken / "log.txt").find("stopped by SIGTERM"), std::string::npos);
    // 3. Resume to the end.
    ASSERT_EQ(run(args(broken, {"--resume"}), log), 0) << read(log);
  } // else the resumed run was killed during the drive and has finished already
  ASSERT_TRUE(fs::exists(broken / "summary.json")) << read(log);
  for (const char *name : {"final_state.csv", "forces.csv", "series.csv", "stress_angular.csv",
                           "packing.csv", "packing.json"})
    EXPECT_TRUE(read(straight / name) == read(broken / name)) << name << " differs";
  EXPECT_EQ(without_timing(nlohmann::json::parse(read(straight / "summary.json"))),
            without_timing(nlohmann::json::parse(read(broken / "summary.json"))));
  for (const auto &e : fs::directory_iterator(broken))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos)
        << "temporary file left: " << e.path();
}

// Poured without friction (study.pour_friction = 0), stopped while pouring and resumed: the
// resumed run pours on without friction and restores it where the uninterrupted run does.
TEST_F(StudyResume, AFrictionlessPourStoppedAndResumedIsBitwiseTheUninterruptedRun) {
  const std::vector<std::string> frictionless = {"--set", "study.pour_friction=0"};
  const fs::path straight = dir / "straight", broken = dir / "broken", log = dir / "log";
  ASSERT_EQ(run(args(straight, frictionless), log), 0) << read(log);
  pid_t pid = spawn(args(broken, frictionless), log);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(broken / "checkpoint.h5"); })) << read(log);
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
  const std::string stopped = read(broken / "log.txt");
  ASSERT_EQ(stopped.find("packing written"), std::string::npos) << "stopped before the packing";
  std::vector<std::string> resume = frictionless;
  resume.push_back("--resume");
  ASSERT_EQ(run(args(broken, resume), log), 0) << read(log);
  for (const char *name : {"packing.csv", "final_state.csv", "forces.csv", "series.csv"})
    EXPECT_TRUE(read(straight / name) == read(broken / name)) << name << " differs";
}

TEST_F(StudyResume, PreviousRunsAreNeitherOverwrittenNorResumedByMistake) {
  const fs::path out = dir / "run";
  const fs::path log = dir / "log";
  // Nothing to resume.
  EXPECT_EQ(run(args(out, {"--resume"}), log), 2);
  EXPECT_NE(read(log).find("no checkpoint.h5"), std::string::npos) << read(log);
  // A SIGTERM early on leaves a checkpoint; the folder now holds a run.
  pid_t pid = spawn(args(out), log);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(out / "checkpoint.h5"); })) << read(log);
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
  fs::remove(log);
  EXPECT_EQ(run(args(out), log), 2) << "a second run into the same folder";
  EXPECT_NE(read(log).find("--overwrite"), std::string::npos) << read(log);
  fs::remove(log);
  EXPECT_EQ(run(args(out, {"--resume", "--set", "study.U0=0.04"}), log), 2);
  EXPECT_NE(read(log).find("another config"), std::string::npos) << read(log);
  EXPECT_NE(read(log).find("U0"), std::string::npos) << read(log);
  // A damaged checkpoint is refused, not used.
  const std::string good = read(out / "checkpoint.h5");
  {
    std::string bad = good;
    bad[bad.size() / 2] = char(bad[bad.size() / 2] ^ 0x33);
    std::ofstream(out / "checkpoint.h5", std::ios::binary) << bad;
  }
  fs::remove(log);
  EXPECT_EQ(run(args(out, {"--resume"}), log), 2) << read(log);
  std::ofstream(out / "checkpoint.h5", std::ios::binary) << good;
  // --overwrite starts afresh.
  fs::remove(log);
  EXPECT_EQ(run(args(out, {"--overwrite"}), log), 0) << read(log);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_EQ(read(out / "log.txt").find("resumed"), std::string::npos);
}

// A kill during an atomic write leaves the writer's temporary file (the file being replaced is
// intact). Resuming, or overwriting, removes those of the run's files and folders, and nothing
// else: not a file of the user's named like one, nor anything in a folder that is not the run's.
TEST_F(StudyResume, TemporaryFilesOfAKilledWriteAreRemovedOnResumeAndOverwrite) {
  const fs::path out = dir / "run", log = dir / "log";
  pid_t pid = spawn(args(out), log);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(out / "checkpoint.h5"); })) << read(log);
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
  fs::create_directories(out / "mine");
  // As io/atomic_file names them, text and HDF5 files alike.
  const std::vector<fs::path> left = {out / ".log.txt.tmp.30109.4", out / ".forces.csv.tmp.7.0",
                                      out / ".checkpoint.h5.tmp.30109.5",
                                      out / ".fields.h5.tmp.12.0",
                                      out / "figures" / ".lift.png.tmp.30110.2"};
  const std::vector<fs::path> kept = {out / "notes.tmp", out / "figures" / "my.tmp.png",
                                      out / ".hidden", out / ".mydata.csv.tmp.1.2",
                                      out / ".mydata.h5.tmp.3.0",
                                      out / "mine" / ".log.txt.tmp.5.6"};
  for (const std::string how : {"--resume", "--overwrite"}) {
    SCOPED_TRACE(how);
    fs::create_directories(out / "figures"); // --overwrite replaces the run's folders whole
    for (const fs::path &p : left)
      std::ofstream(p) << "partial";
    for (const fs::path &p : kept)
      std::ofstream(p) << "mine";
    ASSERT_EQ(run(args(out, {how}), log), 0) << read(log);
    EXPECT_TRUE(fs::exists(out / "summary.json"));
    for (const fs::path &p : left)
      EXPECT_FALSE(fs::exists(p)) << p;
    for (const fs::path &p : kept)
      if (how == "--resume" || p.parent_path() != out / "figures")
        EXPECT_EQ(read(p), "mine") << p;
  }
}

} // namespace

namespace {

TEST_F(StudyResume, ABlowUpStopsTheRunWithADiagnosticAndExitStatus3) {
  // An overlap limit far below the bed's ordinary overlaps (about 1e-3 d here) trips the check
  // as soon as the first grains land: the plumbing of a real blow-up, without making one.
  const fs::path out = dir / "run", log = dir / "log";
  EXPECT_EQ(run(args(out, {"--set", "checks.max_overlap_d=1e-5"}), log), 3) << read(log);
  const std::string text = read(log);
  EXPECT_NE(text.find("blow-up at step"), std::string::npos) << text;
  EXPECT_NE(text.find("overlap"), std::string::npos) << text;
  EXPECT_NE(text.find("grain "), std::string::npos) << text;
  EXPECT_NE(read(out / "log.txt").find("blow-up at step"), std::string::npos);
}

} // namespace

namespace {

// The generic run (no [study]): 400 grains on a lattice falling onto a cylinder and the moving
// bottom wall; SIGTERM then SIGKILL, resumed twice: final_state.csv and series.csv bitwise.
TEST_F(StudyResume, GenericRunKilledAndResumedIsBitwiseTheUninterruptedRun) {
  {
    std::ofstream csv(dir / "state.csv");
    csv << "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n";
    int id = 0;
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 20; ++i, ++id)
          csv << id << "," << (i + 0.5) * 1.8e-3 << "," << (j + 0.5) * 1.8e-3 << ","
              << 9.5e-3 + k * 1.8e-3 << "," << 0.01 * ((id * 7) % 5 - 2) << ",0,0,0,"
              << 0.5 * ((id * 3) % 7 - 3) << ",0,1.5e-3,2500\n";
  }
  std::ofstream(dir / "run.toml")
      << "[domain]\nx = [0.0, 0.036]\ny = [0.0, 0.009]\nz = [0.0, 0.02]\n"
         "[time]\ndt = 1e-5\nsteps = 12000\n[particles]\nfile = \"state.csv\"\n"
         "[bottom_wall]\nz = 0.0\nvelocity = [0.02, 0.0, 0.0]\n"
         "[cylinder]\ncenter = [0.018, 0.005]\ndiameter = 0.004\n"
         "[output]\nseries_every = 100\n[checkpoint]\nevery = 500\n";
  const auto gargs = [&](const fs::path &out, std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {
        "run", (dir / "run.toml").string(), "--out", out.string(), "--threads", "1"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const fs::path straight = dir / "g_straight", broken = dir / "g_broken", log = dir / "g.log";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(gargs(straight), log), 0) << read(log);
  const double straight_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // SIGTERM after the first checkpoint: exit 143.
  pid_t pid = spawn(gargs(broken), log);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(broken / "checkpoint.h5"); })) << read(log);
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
  // SIGKILL at a random moment of the resumed run.
  std::mt19937 rng(std::random_device{}());
  const double fraction = std::uniform_real_distribution<double>(0.1, 0.5)(rng);
  pid = spawn(gargs(broken, {"--resume"}), log);
  std::this_thread::sleep_for(std::chrono::duration<double>(fraction * straight_s));
  if (running(pid))
    kill(pid, SIGKILL);
  wait_for(pid);
  if (!fs::exists(broken / "final_state.csv"))
    ASSERT_EQ(run(gargs(broken, {"--resume"}), log), 0) << read(log);
  EXPECT_TRUE(read(straight / "final_state.csv") == read(broken / "final_state.csv"));
  EXPECT_TRUE(read(straight / "series.csv") == read(broken / "series.csv"));
  EXPECT_FALSE(fs::exists(broken / "checkpoint.h5"));
  EXPECT_EQ(run(gargs(broken), log), 2) << "a finished run is not overwritten by mistake";
}

} // namespace
