// A campaign (configs/campaigns/smoke.toml: three tiny cases, a few seconds each on one core)
// killed with SIGKILL mid-case, or stopped with SIGTERM, and resumed with --resume ends with the
// index of the campaign never stopped and bitwise its case outputs; a failing case does not stop
// the others and is recorded with its exit status and last line; a bad campaign file exits 2.
#include <signal.h>

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "invariance/process_util.hpp"

namespace {

namespace fs = std::filesystem;
using namespace granlift::test;

const std::string kSmoke = GRANLIFT_SOURCE_DIR "/configs/campaigns/smoke.toml";

class CampaignResume : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("granlift_campaign_" + std::to_string(::getpid()) + "_" +
                                       std::to_string(std::random_device{}()));
    fs::create_directories(dir);
  }
  void TearDown() override {
    if (!HasFailure())
      fs::remove_all(dir);
    else
      std::fprintf(stderr, "campaign folders kept in %s\n", dir.c_str());
  }
  static std::vector<std::string> args(const std::string &file, const fs::path &out,
                                       std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {"campaign", file, "--out", out.string(), "--jobs", "1",
                                  "--threads", "1"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  fs::path dir;
};

// The index without what depends on the machine's speed.
nlohmann::json index_without_timing(const fs::path &campaign) {
  nlohmann::json j = nlohmann::json::parse(read(campaign / "campaign.json"));
  for (nlohmann::json &c : j.at("cases")) c["summary"] = without_timing(c["summary"]);
  return j;
}

void expect_same_cases(const fs::path &a, const fs::path &b) {
  const nlohmann::json ia = index_without_timing(a), ib = index_without_timing(b);
  EXPECT_EQ(ia, ib);
  for (const nlohmann::json &c : ia.at("cases")) {
    const std::string folder = c.at("folder");
    EXPECT_EQ(c.at("status"), "done") << folder;
    for (const char *name : {"final_state.csv", "forces.csv", "series.csv", "stress_angular.csv",
                             "config.toml", "packing.csv"})
      EXPECT_TRUE(read(a / folder / name) == read(b / folder / name)) << folder << "/" << name;
  }
}

TEST_F(CampaignResume, KilledOrStoppedAndResumedGivesTheUninterruptedCampaign) {
  const fs::path straight = dir / "straight", broken = dir / "broken";
  ASSERT_EQ(run(args(kSmoke, straight), dir / "straight.log"), 0) << read(dir / "straight.log");
  const nlohmann::json index = nlohmann::json::parse(read(straight / "campaign.json"));
  ASSERT_EQ(index.at("cases").size(), 3u);
  const fs::path second = broken / index.at("cases")[1].at("folder").get<std::string>();

  // SIGKILL once the second case has written a checkpoint: its run dies with the campaign.
  const fs::path log = dir / "broken.log";
  pid_t pid = spawn(args(kSmoke, broken), log);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(second / "checkpoint.h5"); })) << read(log);
  kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
  EXPECT_NE(read(broken / "campaign.json").find("\"running\""), std::string::npos);
  // Without --resume the folder is refused.
  EXPECT_EQ(run(args(kSmoke, broken), log), 2) << read(log);
  EXPECT_NE(read(log).find("--resume"), std::string::npos) << read(log);

  // Resumed, then SIGTERM once the third case runs: every case stops at a checkpoint.
  const fs::path third = broken / index.at("cases")[2].at("folder").get<std::string>();
  pid = spawn(args(kSmoke, broken, {"--resume"}), log);
  if (wait_until(pid, [&] { return fs::exists(third / "checkpoint.h5"); })) {
    kill(pid, SIGTERM);
    EXPECT_EQ(wait_for(pid), 128 + SIGTERM) << read(log);
    EXPECT_NE(read(broken / "campaign.json").find("\"interrupted\""), std::string::npos);
    ASSERT_EQ(run(args(kSmoke, broken, {"--resume"}), log), 0) << read(log);
  } // else it had finished already
  expect_same_cases(straight, broken);
  EXPECT_NE(read(second / "log.txt").find("resumed from"), std::string::npos);
  // A finished campaign resumed again runs nothing and keeps its index.
  ASSERT_EQ(run(args(kSmoke, broken, {"--resume"}), log), 0) << read(log);
  expect_same_cases(straight, broken);
  // The status command prints every case.
  ASSERT_EQ(run({"campaign", "status", broken.string()}, dir / "status.log"), 0);
  for (const nlohmann::json &c : index.at("cases"))
    EXPECT_NE(read(dir / "status.log").find(c.at("name").get<std::string>()), std::string::npos);
}

// A campaign folder written by an earlier granlift, whose case configs lack keys added since
// (here the contact law's and the grain sizes'), resumes: those keys take their defaults. A
// changed value is still refused.
TEST_F(CampaignResume, AFolderOfAnEarlierVersionResumesAndAChangedValueIsRefused) {
  const fs::path out = dir / "c", log = dir / "log";
  const std::vector<std::string> emit = {"--emit", "slurm"};
  ASSERT_EQ(run(args(kSmoke, out, emit), log), 0) << read(log);
  const nlohmann::json index = nlohmann::json::parse(read(out / "campaign.json"));
  const fs::path config = out / std::string(index.at("cases").at(0).at("folder")) / "config.toml";
  std::string older, line;
  std::istringstream lines(read(config));
  while (std::getline(lines, line))
    if (line.rfind("contact_", 0) != 0 && line.rfind("size_", 0) != 0) older += line + "\n";
  ASSERT_NE(older, read(config));
  std::ofstream(config, std::ios::trunc) << older;
  std::vector<std::string> resume = emit;
  resume.push_back("--resume");
  EXPECT_EQ(run(args(kSmoke, out, resume), log), 0) << read(log);
  std::string changed = older;
  changed.replace(changed.find("seed = "), 8, "seed = 9");
  std::ofstream(config, std::ios::trunc) << changed;
  EXPECT_EQ(run(args(kSmoke, out, resume), log), 2);
  EXPECT_NE(read(log).find("has another config"), std::string::npos) << read(log);
}

// A campaign grown by cases at its end resumes: the done case is kept as it was (not run
// again), the new one runs. A case removed or renamed is refused by name.
TEST_F(CampaignResume, CasesAddedAtTheEndRunAndTheOthersAreKept) {
  const fs::path file = dir / "grown.toml", out = dir / "out", log = dir / "log";
  const std::string base = "[campaign]\nbase = \"" GRANLIFT_SOURCE_DIR
                           "/configs/campaigns/smoke_base.toml\"\n"
                           "[[case]]\nname = \"first\"\nstudy.displacement_D = 0.2\n";
  std::ofstream(file) << base;
  ASSERT_EQ(run(args(file.string(), out), log), 0) << read(log);
  const std::string forces = read(out / "cases" / "first" / "forces.csv");
  const auto written = fs::last_write_time(out / "cases" / "first" / "summary.json");
  std::ofstream(file, std::ios::trunc)
      << base << "[[case]]\nname = \"second\"\nstudy.displacement_D = 0.2\nstudy.seed = 2\n";
  ASSERT_EQ(run(args(file.string(), out, {"--resume"}), log), 0) << read(log);
  const nlohmann::json j = nlohmann::json::parse(read(out / "campaign.json"));
  ASSERT_EQ(j.at("cases").size(), 2u);
  EXPECT_EQ(j.at("cases")[0].at("status"), "done");
  EXPECT_EQ(j.at("cases")[1].at("status"), "done");
  EXPECT_EQ(read(out / "cases" / "first" / "forces.csv"), forces);
  EXPECT_EQ(fs::last_write_time(out / "cases" / "first" / "summary.json"), written)
      << "the done case ran again";
  std::ofstream(file, std::ios::trunc)
      << "[campaign]\nbase = \"" GRANLIFT_SOURCE_DIR "/configs/campaigns/smoke_base.toml\"\n"
      << "[[case]]\nname = \"second\"\nstudy.displacement_D = 0.2\nstudy.seed = 2\n";
  EXPECT_EQ(run(args(file.string(), out, {"--resume"}), log), 2);
  EXPECT_NE(read(log).find("the campaign's case 1 is 'second', the one in"), std::string::npos)
      << read(log);
}

TEST_F(CampaignResume, AFailingCaseIsRecordedAndTheOthersRun) {
  const fs::path file = dir / "failing.toml";
  std::ofstream(file) << "[campaign]\nbase = \"" GRANLIFT_SOURCE_DIR
                         "/configs/campaigns/smoke_base.toml\"\n"
                         "[[case]]\nname = \"blows\"\nchecks.max_overlap_d = 1e-5\n"
                         "[[case]]\nname = \"sound\"\nstudy.displacement_D = 0.2\n";
  const fs::path out = dir / "out", log = dir / "log";
  EXPECT_EQ(run(args(file.string(), out), log), 1) << read(log);
  const nlohmann::json j = nlohmann::json::parse(read(out / "campaign.json"));
  const nlohmann::json &blows = j.at("cases")[0], &sound = j.at("cases")[1];
  EXPECT_EQ(blows.at("status"), "failed");
  EXPECT_EQ(blows.at("exit_status"), 3);
  EXPECT_NE(blows.at("last_line").get<std::string>().find("blow-up at step"), std::string::npos)
      << blows.at("last_line");
  EXPECT_EQ(sound.at("status"), "done");
  EXPECT_EQ(sound.at("exit_status"), 0);
  EXPECT_GT(sound.at("summary").at("Cd").get<double>(), 0.0);
  EXPECT_NE(read(out / "cases.csv").find(",failed,3,"), std::string::npos)
      << read(out / "cases.csv");

  // A bad campaign file: exit status 2, one line naming the key.
  std::ofstream(file) << "[campaign]\nbase = \"" GRANLIFT_SOURCE_DIR
                         "/configs/campaigns/smoke_base.toml\"\n[vary]\nstudy.U0 = 0.02\n";
  fs::remove(log);
  EXPECT_EQ(run(args(file.string(), dir / "bad"), log), 2) << read(log);
  EXPECT_NE(read(log).find("'vary.study.U0' must be a list of values"), std::string::npos)
      << read(log);
}

} // namespace
