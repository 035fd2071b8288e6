#include "granlift/perf/bench_scale.hpp"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/machine.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

namespace {

struct Size {
  int tx, ty;
  double z_cut;
};
constexpr Size kSizes[] = {{1, 1, 0.0070},     {1, 1, 0.0140},     {1, 1, 0.0280},
                           {1, 1, kBenchBoxZ}, {2, 1, kBenchBoxZ}, {2, 2, kBenchBoxZ},
                           {4, 2, kBenchBoxZ}, {4, 3, kBenchBoxZ}};
constexpr std::size_t kSizeCount = std::size(kSizes);

// Per size: ns per particle-step of each round, in total and per stage.
struct Timing {
  std::size_t particles = 0;
  std::int64_t steps = 0;
  double rss_per_particle = 0, contacts_per_particle = 0;
  std::vector<double> total, pairs, bodies, integrate, rebuild;
};
using Timings = std::array<Timing, kSizeCount>;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// One run of size `sz`, added to `tm`.
void time_size(const Particles &bed, const Size &sz, std::int64_t steps, bool first_round,
               Timing &tm) {
  Simulation sim = make_bed_benchmark(bed, sz.tx, sz.ty, sz.z_cut);
  // Each size runs at least `steps` steps and as many particle-steps as the whole bed does
  // in `steps` (the small beds' runs are otherwise too short to time on a noisy machine).
  const std::int64_t n = std::int64_t(sim.particle_count());
  const std::int64_t size_steps = std::max(steps, (steps * std::int64_t(bed.size()) + n - 1) / n);
  const StageTimes t0 = sim.stage_times();
  const BenchResult r = run_benchmark(sim, size_steps);
  const StageTimes &t = sim.stage_times();
  const double per = 1e9 / (double(r.particles) * double(r.steps));
  tm.particles = r.particles;
  tm.steps = r.steps;
  if (first_round)
    tm.rss_per_particle = peak_rss_bytes() / double(r.particles);
  tm.contacts_per_particle = r.contacts_per_particle;
  tm.total.push_back(1e9 / r.particle_steps_per_s);
  tm.pairs.push_back((t.pair_forces - t0.pair_forces) * per);
  tm.bodies.push_back((t.bodies - t0.bodies) * per);
  tm.integrate.push_back((t.integrate - t0.integrate) * per);
  tm.rebuild.push_back((t.rebuild - t0.rebuild) * per);
}

Timings measure(const Particles &bed, std::int64_t steps, int rounds) {
  Timings timing;
  for (int round = 1; round <= rounds; ++round)
    for (std::size_t k = 0; k < kSizeCount; ++k) {
      Timing &tm = timing[k];
      time_size(bed, kSizes[k], steps, round == 1, tm);
      if (rounds > 1)
        fmt::print(stderr, "round {}/{}: {} grains, {:.1f} ns per particle-step\n", round, rounds,
                   tm.particles, tm.total.back());
    }
  return timing;
}

void print_table(const Timings &timing, bool profile) {
  fmt::print("{:>9} {:>7} {:>16} {:>14} {:>15} {:>15} {:>13}", "particles", "steps",
             "particle-steps/s", "ns/particle-step", "(range)", "peak RSS B/part", "contacts/part");
  if (profile) // the same split as bench --profile, in ns per particle-step
    fmt::print(" {:>7} {:>7} {:>7} {:>7}", "pairs", "bodies", "integr", "rebuild");
  fmt::print("\n");
  for (const Timing &tm : timing) {
    const double ns = median(tm.total);
    const auto [mn, mx] = std::minmax_element(tm.total.begin(), tm.total.end());
    fmt::print("{:>9} {:>7} {:>16.4g} {:>14.1f} {:>15} {:>15.0f} {:>13.2f}", tm.particles, tm.steps,
               1e9 / ns, ns, fmt::format("{:.1f}-{:.1f}", *mn, *mx), tm.rss_per_particle,
               tm.contacts_per_particle);
    if (profile)
      fmt::print(" {:>7.1f} {:>7.1f} {:>7.1f} {:>7.1f}", median(tm.pairs), median(tm.bodies),
                 median(tm.integrate), median(tm.rebuild));
    fmt::print("\n");
  }
}

// Largest over smallest of cost(size) over the sizes: of the medians, and of each round on its
// own (on a noisy machine the ratio of medians hides how far one pass over the sizes swings).
void print_spread(const Timings &timing, int rounds) {
  const auto spread = [&](auto &&cost) {
    std::vector<double> c;
    for (const Timing &tm : timing)
      c.push_back(cost(tm));
    const auto [mn, mx] = std::minmax_element(c.begin(), c.end());
    return *mx / *mn;
  };
  std::string by_round;
  for (int round = 0; rounds > 1 && round < rounds; ++round)
    by_round += fmt::format("{}{:.2f}", round == 0 ? "; by round: " : ", ",
                            spread([&](const Timing &tm) { return tm.total[std::size_t(round)]; }));
  fmt::print("largest / smallest cost per particle-step: {:.2f}{}\n",
             spread([&](const Timing &tm) { return median(tm.total); }),
             rounds > 1 ? fmt::format(" (medians of {} rounds{})", rounds, by_round) : "");
}

} // namespace

int bench_scale(const Particles &bed, std::int64_t steps, int rounds, bool profile) {
  const Timings timing = measure(bed, steps, rounds);
  print_table(timing, profile);
  print_spread(timing, rounds);
  return 0;
}

} // namespace granlift
