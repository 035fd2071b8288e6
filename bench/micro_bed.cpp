// Google Benchmark: one step of the standard bed benchmark, cut and tiled to several sizes
// (the cost per particle-step should not depend on N). `granlift bench` is the reference
// number; this is for comparing variants of the engine back to back.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "granlift/perf/bench_bed.hpp"
#include "granlift/perf/bed_benchmark.hpp"

namespace {

const granlift::Particles &bed() {
  static const granlift::Particles p = granlift::bench_bed();
  return p;
}

// One step of `sim` per iteration, with its particle count and particle-steps per second.
void time_steps(benchmark::State &state, granlift::Simulation &sim) {
  for (auto _ : state) sim.step();
  state.counters["particles"] = double(sim.particles().size());
  state.counters["particle_steps_per_s"] = benchmark::Counter(
      double(sim.particles().size()) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_BedStep(benchmark::State &state) {
  const int tiles = int(state.range(0));
  const double z_cut = state.range(1) > 0 ? 1e-3 * double(state.range(1)) : granlift::kBenchBoxZ;
  granlift::Simulation sim = granlift::make_bed_benchmark(bed(), tiles, 1, z_cut);
  time_steps(state, sim);
}
// (tiles along x, z cut in mm; 0 = whole bed)
BENCHMARK(BM_BedStep)->Args({1, 7})->Args({1, 0})->Args({4, 0})->Unit(benchmark::kMillisecond);

// The whole bed with its top 3 mm 60 times denser, as a study's lid: two grain kinds, so the
// pair pass takes the per-species coefficients (the path the studies run).
void BM_BedStepWithLid(benchmark::State &state) {
  granlift::Particles p = bed();
  double top = 0.0;
  for (const double z : p.z) top = std::max(top, z);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.z[i] > top - 3e-3) p.density[i] *= 60.0;
  granlift::Simulation sim = granlift::make_bed_benchmark(p);
  time_steps(state, sim);
}
BENCHMARK(BM_BedStepWithLid)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
