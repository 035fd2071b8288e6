// The benchmark's beds (perf/bench_bed.hpp): where each is cached.
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "granlift/perf/bench_bed.hpp"

namespace granlift {
namespace {

// Each bed of the benchmark has its own cache file: one size (the name kept from before sizes
// existed), the experiment's sizes, another spread, another seed.
TEST(BenchBedFile, EachSizeSpreadAndSeedHasItsOwnCache) {
  const std::filesystem::path dir = "cache";
  EXPECT_EQ(bench_bed_file(dir, 1).filename().string(),
            fmt::format("bed-seed1-r{}.csv", kBenchBedRecipe));
  EXPECT_EQ(bench_bed_file(dir, 1, 0.0566).filename().string(),
            fmt::format("bed-seed1-sizes0.0566-r{}.csv", kBenchBedRecipe));
  EXPECT_NE(bench_bed_file(dir, 1, 0.0566), bench_bed_file(dir, 1, 0.05));
  EXPECT_NE(bench_bed_file(dir, 1, 0.0566), bench_bed_file(dir, 2, 0.0566));
}

} // namespace
} // namespace granlift
