// A run's progress file (study/progress_file.hpp) and what a campaign reads from it
// (campaign/estimate.hpp: a running case's particle-steps done, the rate of late).
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "granlift/campaign/estimate.hpp"
#include "granlift/study/progress_file.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

class ProgressFile : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("granlift_progress_" + std::string(
                                      ::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(ProgressFile, ARecordReadsBackAsWritten) {
  const study::ProgressRecord r{"pour pass 2", 1500, 9000, 12.5, 62.25};
  study::write_progress(dir / "progress.json", r);
  const auto back = study::read_progress(dir / "progress.json");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->phase, r.phase);
  EXPECT_EQ(back->done, r.done);
  EXPECT_EQ(back->total, r.total);
  EXPECT_EQ(back->elapsed_s, r.elapsed_s);
  EXPECT_EQ(back->left_s, r.left_s);
}

TEST_F(ProgressFile, AMissingOrForeignFileIsNoRecord) {
  EXPECT_FALSE(study::read_progress(dir / "none.json"));
  for (const char *text : {"", "not json", "{\"phase\": \"drive\"}", "[1, 2]",
                           "{\"phase\": 3, \"done\": 1, \"total\": 2, \"elapsed_s\": 0, "
                           "\"left_s\": 0}"}) {
    std::ofstream(dir / "bad.json") << text;
    EXPECT_FALSE(study::read_progress(dir / "bad.json")) << text;
  }
}

// A case of 1,000 grains: 20,000 steps of preparation, 60,000 of drive.
constexpr campaign::CaseEstimate kCase{1000, 20000, 60000};

TEST(CaseProgress, InTheDriveItIsThePreparationAndTheDrivesShare) {
  const study::ProgressRecord at_44{study::kDrivePhase, 26400, 60000, 100, 127};
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, at_44, 0.0),
                   1000 * (20000 + 0.44 * 60000));
  // Whatever the time model says: the file is what the case has done.
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, at_44, 1e12),
                   1000 * (20000 + 0.44 * 60000));
  const study::ProgressRecord end{study::kDrivePhase, 60000, 60000, 100, 0};
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, end, 0.0), kCase.particle_steps());
}

TEST(CaseProgress, BeforeTheDriveItIsTheTimeModelAtMostThePreparation) {
  const study::ProgressRecord pouring{"pour pass 1", 100, 9000, 1, 90};
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, pouring, 5e6), 5e6);
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, pouring, 1e12), 1000 * 20000.0);
  EXPECT_DOUBLE_EQ(campaign::progress_particle_steps(kCase, std::nullopt, 5e6), 5e6);
}

// Cases at 2e6 particle-steps/s, then stopped for ten minutes (SIGSTOP: no samples), then on
// at the same rate: the campaign's rate is the pause's average while the pause is within the
// window, and 2e6 again once it is older than the window.
TEST(RecentRate, APauseLeavesTheRateOnceOlderThanTheWindow) {
  campaign::RecentRate rate(1200);
  EXPECT_FALSE(rate.rate().has_value()) << "no samples";
  rate.add(10, 0);
  EXPECT_FALSE(rate.rate().has_value()) << "one sample";
  double ps = 0;
  for (double t = 20; t <= 1800; t += 10)
    rate.add(t, ps += 2e7);
  EXPECT_DOUBLE_EQ(*rate.rate(), 2e6);
  const double resumed = 1800 + 600;
  rate.add(resumed, ps);  // nothing done while stopped
  EXPECT_DOUBLE_EQ(*rate.rate(), 1e6) << "the window's 1200 s: 600 s of work at 2e6, the pause";
  for (double t = resumed + 10; t <= resumed + 1210; t += 10)
    rate.add(t, ps += 2e7);
  EXPECT_DOUBLE_EQ(*rate.rate(), 2e6) << "the pause is past the window";
}

TEST(RecentRate, NoWorkOrNoTimeIsNoRate) {
  campaign::RecentRate rate(1200);
  rate.add(10, 5e6);
  rate.add(10, 6e6);
  EXPECT_FALSE(rate.rate().has_value()) << "no time between the samples";
  rate.add(20, 5e6);
  rate.add(30, 5e6);
  EXPECT_FALSE(rate.rate().has_value()) << "no work since the oldest sample";
}

} // namespace
} // namespace granlift
