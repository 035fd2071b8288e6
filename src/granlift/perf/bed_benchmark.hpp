#pragma once
// The standard sheared-bed benchmark (`granlift bench`): the settled bed of perf/bench_bed.hpp
// (or a state CSV) in a 0.06 x 0.015 m box periodic in x, y, a flat bottom plane
// at z = 0 moving at 0.01 m/s along x, gravity, dt = 1e-5 s, skin 0.1 d. Larger and smaller
// systems for the scaling curve are made by tiling the periodic bed in x, y and cutting it in z.
#include <cstdint>

#include "granlift/core/particles.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

inline constexpr double kBenchBoxX = 0.06, kBenchBoxY = 0.015, kBenchBoxZ = 0.08;

// The benchmark system from `bed`: `tiles_x` x `tiles_y` copies of the periodic bed, keeping
// grains with z < z_cut. A cut bed is a valid bed on the plane but not at rest: relieved of its
// overburden it rebounds, loses most of its contacts for a few hundred steps and settles back
// slowly (the bed cut at 7 mm: 4.5 contacts per grain, 0.5 after 500 steps, 3.9 after 3,000).
// With a `domain`, this process's part of it (Simulation's constructor).
Simulation make_bed_benchmark(const Particles &bed, int tiles_x = 1, int tiles_y = 1,
                              double z_cut = kBenchBoxZ, Domain *domain = nullptr);

// The benchmark's grains with a rolling resistance mu_r (`granlift bench --rolling-friction`:
// what it costs; 0 leaves the paper's model).
void set_rolling_friction(Simulation &sim, double mu_r);

struct BenchResult {
  std::size_t particles = 0;
  std::int64_t steps = 0, rebuilds = 0;
  double wall_s = 0, particle_steps_per_s = 0, contacts_per_particle = 0;
};

BenchResult run_benchmark(Simulation &sim, std::int64_t steps);

} // namespace granlift
