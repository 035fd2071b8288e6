#pragma once
// `granlift bench` and `granlift bench-bed` (README): the standard sheared-bed benchmark run and
// its report, and the bench bed made or read from its cache.
#include <cstdint>
#include <filesystem>
#include <string>

#include "granlift/core/particles.hpp"

namespace granlift {

struct BenchOptions {
  std::string state;          // state CSV to run; empty: the bench bed
  std::int64_t steps = 20000; // steps to run
  bool record = false;        // append the result as one JSON line to the results file
  bool profile = false;       // print (and record) the time spent in each stage
  bool scale = false;         // the scaling curve instead (perf/bench_scale.hpp)
  int rounds = 1;             // with scale: runs of every size
  std::string final_state;    // where to write the state after the last step; empty: nowhere
  int tiles_x = 1;            // copies of the bed along x (perf/bed_benchmark.hpp)
  double rolling_friction = 0; // mu_r of the grains (0: the paper's model)
  double size_std = 0;         // > 0: the bench bed of these sizes (perf/bench_bed.hpp)
};

// Runs the benchmark and prints its report on stdout; with `record`, appends the result as one
// JSON line to `results` (throws std::runtime_error if it cannot). Returns the exit status.
int bench_command(const BenchOptions &opt, const std::filesystem::path &results);

// The bed a benchmark runs: the state CSV `opt.state`, or the bench bed of `opt.size_std`
// (perf/bench_bed.hpp; made first if need be, with progress lines when `verbose`).
Particles bench_bed_of(const BenchOptions &opt, bool verbose);

// The cached bed of `seed` and `size_std` (made first if need be): its path, grains and
// contacts per grain on stdout; with `out`, a copy written there (atomically). Returns the
// exit status.
int bench_bed_command(std::uint64_t seed, const std::string &out, bool remake,
                      double size_std = 0.0);

} // namespace granlift
