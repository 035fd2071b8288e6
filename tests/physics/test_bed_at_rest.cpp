// Bed at rest (physics.md §6): once a bed has settled on the bottom, the vertical force the
// grains exert on it equals their total weight, to 0.5 %. Benchmark box (x 0..0.06,
// y 0..0.015, z 0..0.08, periodic in x, y), bottom PlaneWall at z = 0 at rest, g = -9.81,
// dt = 1e-5 s, grains from the bench bed (perf/bench_bed.hpp).
//
// Only the lower part of the bed is used (z < 10.5 mm: 7 layers, about 3,100 of the 15,960 grains),
// because the full bed does not settle in affordable time. Measured in Release on one core
// (about 4.6 million particle-steps/s on the full bed): the full bed starts with the bottom
// force at 0.88 W and rings in its vertical mode (period 25 ms) with the bottom force swinging
// between 0.86 W and 1.17 W; the swing decays by only about 7 % per period (the δ^(1/4)
// contact damping is weak at such a low frequency), still ±10 % after 0.2 s (20,000 steps,
// about 70 s). Reaching ±0.5 % would take some 40 more periods, over 100,000 steps (~7 min).
// The 7-layer bed first springs up (its bottom was compressed by the overburden that was cut
// away: bottom force 4.5 W at t = 0), then settles: bottom force within 0.4 % of W after
// 10,000 steps and within 0.1 % from 12,000; the settling criterion below is met after 15,000
// steps (7.5 s on one core), and the bottom force is then 1.00003 W on average over the next
// 1000 steps, 1.1e-3 from W at worst.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

#include <gtest/gtest.h>

#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

constexpr double kCut = 10.5e-3; // keep grains with centres below this height [m]

TEST(BedAtRest, BottomForceEqualsTheWeightOfTheSettledBed) {
  const Particles all = test::bench_bed();
  Particles grains = test::select(all, [&](std::size_t i) { return all.z[i] < kCut; });
  ASSERT_GT(grains.size(), 3000u);

  SimulationSetup setup;
  setup.box = test::bench_box();
  setup.walls = {PlaneWall{0.0, true}}; // at rest
  setup.dt = 1e-5;
  setup.gravity = {0, 0, -9.81};
  const double g = -setup.gravity[2], d = setup.material.diameter;
  double weight = 0;
  for (double inv_m : grains.inv_mass)
    weight += g / inv_m;
  Simulation sim(setup, std::move(grains));

  // Settled: the kinetic energy, sampled every 100 steps, has stayed below 1e-6 of W d (the
  // work of lifting the bed by one grain diameter) over the last 2000 steps (20 ms, a few
  // periods of the bed's vertical mode). Measured: 15,000 steps.
  constexpr double kEnergy = 1e-6;
  constexpr int kSample = 100, kWindow = 20, kMaxSteps = 40000;
  std::deque<double> recent;
  int steps = 0;
  while (true) {
    sim.run(kSample);
    steps += kSample;
    recent.push_back(sim.kinetic_energy() / (weight * d));
    if (recent.size() > kWindow)
      recent.pop_front();
    if (recent.size() == kWindow && *std::max_element(recent.begin(), recent.end()) < kEnergy)
      break;
    ASSERT_LT(steps, kMaxSteps) << "not settled: kinetic energy " << recent.back() << " W d after "
                                << steps << " steps";
  }

  // The force of the grains on the bottom is negative (they push it down). Averaged over the
  // next 1000 steps (10 ms) and checked at every one of them.
  double sum = 0, worst = 0;
  constexpr int kAverage = 1000;
  for (int s = 0; s < kAverage; ++s) {
    sim.step();
    const double ratio = -sim.wall_force(0)[2] / weight;
    sum += ratio;
    worst = std::max(worst, std::fabs(ratio - 1.0));
  }
  const double mean = sum / kAverage;
  std::printf("[ bed at rest ] %zu grains, settled after %d steps (kinetic energy %.2e W d); "
              "bottom force / weight: mean %.6f over %d steps, worst deviation %.2e\n",
              sim.particles().size(), steps, recent.back(), mean, kAverage, worst);
  EXPECT_NEAR(mean, 1.0, 5e-3) << "mean over " << kAverage << " steps";
  EXPECT_LT(worst, 5e-3) << "at some step of the window";
  EXPECT_GT(sim.wall_contacts(0), std::int64_t(300)) << "the bed should rest on the bottom";
  // At rest the bottom carries no net shear either.
  EXPECT_LT(std::hypot(sim.wall_force(0)[0], sim.wall_force(0)[1]), 5e-3 * weight);
}

} // namespace
} // namespace granlift
