// Energy conservation (physics.md §6 row "energy"): an elastic (e = 1), frictionless (mu = 0)
// gas without gravity, periodic in x and y and closed in z by two elastic plane walls, keeps its
// total kinetic energy.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

// 100 grains on a 5 x 5 x 4 lattice in a (10 d)^2 x 10 d box (solid fraction 0.05), velocity
// components uniform in [-0.3, 0.3] m/s (fixed seed), walls at z = 0 (up) and z = 10 d (down).
// dt = 1e-6 s (t_c/190 for the fastest grain-grain impacts, ~1 m/s), 1e5 steps.
// Reference: kinetic energy constant, drift below 1e-6 relative over 1e5 steps. It is compared
// at the instants when nothing touches (no pair and no wall contact), where the elastic energy
// stored in contacts is zero; every 10th step is examined. Rotation stays exactly zero
// (mu = 0: no tangential force).
TEST(EnergyConservation, ElasticFrictionlessGasKeepsKineticEnergy) {
  Material mat;
  mat.restitution = 1.0;
  mat.friction = 0.0;
  const double d = mat.diameter, L = 10.0 * d;
  SimulationSetup setup = quiet_setup(mat, make_box(L, L, L), 1e-6);
  setup.walls.push_back(PlaneWall{0.0, true});
  setup.walls.push_back(PlaneWall{L, false});
  std::mt19937_64 rng(20240611);
  auto uniform = [&rng](double a, double b) {
    return a + (b - a) * double(rng() >> 11) * 0x1.0p-53;
  };
  Particles p;
  std::int64_t id = 0;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vec3 x{(i + 0.5) * 2.0 * d, (j + 0.5) * 2.0 * d, (k + 0.5) * 2.5 * d};
        const Vec3 v{uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3)};
        add_grain(p, id++, x, v, {}, mat);
      }
  Simulation sim(setup, std::move(p));
  ASSERT_EQ(sim.pair_contacts(), 0);
  const double e0 = sim.kinetic_energy();

  auto touching = [&sim](std::int64_t &pairs, std::int64_t &walls) {
    pairs = sim.pair_contacts();
    walls = sim.wall_contacts(0) + sim.wall_contacts(1);
    return pairs + walls > 0;
  };
  double worst = 0.0, last = 0.0;
  std::int64_t samples = 0, pair_starts = 0, wall_starts = 0, prev_pairs = 0, prev_walls = 0;
  for (std::int64_t s = 1; s <= 100000; ++s) {
    sim.step();
    std::int64_t pairs = 0, walls = 0;
    const bool busy = touching(pairs, walls);
    pair_starts += std::max<std::int64_t>(0, pairs - prev_pairs);
    wall_starts += std::max<std::int64_t>(0, walls - prev_walls);
    prev_pairs = pairs;
    prev_walls = walls;
    if (busy || s % 10 != 0) continue;
    last = (sim.kinetic_energy() - e0) / e0;
    worst = std::max(worst, std::fabs(last));
    ++samples;
  }
  // The gas did collide, with itself and with both walls, and was sampled throughout.
  EXPECT_GT(pair_starts, 100);
  EXPECT_GT(wall_starts, 20);
  EXPECT_GT(samples, 1000);
  EXPECT_EQ(sim.rotational_energy(), 0.0);
  EXPECT_LT(worst, 1e-6);
  report("energy max |dE|/E0 over contact-free instants", 1e5, worst);
  report("energy last contact-free dE/E0", 1e5, last);
  report("energy pair collisions", 1e5, double(pair_starts));
  report("energy wall collisions", 1e5, double(wall_starts));
}

} // namespace
} // namespace granlift
