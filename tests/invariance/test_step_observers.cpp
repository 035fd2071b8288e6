// A step leaves its closing half-kick pending and the next step does it with its opening one;
// whoever reads the state in between settles it first (Simulation::settle). Looking, or
// changing a group, must therefore not change the trajectory by a single bit. And the pair
// forces of a step are there for the measurements only when that step was asked to keep them.
#include <gtest/gtest.h>

#include <stdexcept>

#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

constexpr std::int64_t kSteps = 400, kChange = 157;

// The dragged slab with its highest tenth of grains in a lid group (x velocity imposed, no
// spin), set free at step kChange through groups(): the closing half-kick of that step must
// still treat them as lid grains.
Simulation slab_with_lid() {
  SimulationSetup s = test::dragged_slab_setup();
  s.groups = {Group{}, test::kinematic_group(Motion::lid, 0.004)};
  Particles p = test::dragged_slab();
  double top = 0;
  for (double z : p.z)
    top = std::max(top, z);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.z[i] > 0.9 * top)
      p.group[i] = 1;
  return Simulation(s, std::move(p));
}

TEST(StepObservers, LookingBetweenStepsLeavesTheTrajectoryBitwiseTheSame) {
  Simulation quiet = slab_with_lid(), watched = slab_with_lid();
  double seen = 0; // keep the looks from being optimised away
  for (std::int64_t k = 1; k <= kSteps; ++k) {
    quiet.step();
    watched.step();
    if (k % 7 == 0)
      seen += watched.particles().vx[0];
    if (k % 11 == 0)
      seen += watched.kinetic_energy() + watched.rotational_energy();
    if (k % 13 == 0)
      EXPECT_FALSE(watched.inspect(0.1).failure);
    if (k % 17 == 0)
      seen += double(watched.state().particles.size());
    if (k % 19 == 0) {
      // The positions without settling are those of the settled state: settling moves no grain.
      const std::vector<double> z = watched.positions().z;
      EXPECT_EQ(z, watched.particles().z) << "step " << k;
    }
    if (k % 5 == 0)
      seen += watched.positions().x[1];
    if (k == kChange) {
      // One twin has settled just before (a look), the other settles inside groups(): the
      // closing half-kick of this step must use this step's motion in both.
      if (watched.particles().size() == 0)
        seen += 1;
      quiet.groups()[1].motion = Motion::free;
      watched.groups()[1].motion = Motion::free;
    }
  }
  EXPECT_TRUE(std::isfinite(seen));
  // Nor what a step costs: the steps after a look drift inside the pair pass as the others do.
  EXPECT_EQ(watched.fused_steps(), quiet.fused_steps());
  EXPECT_GT(quiet.fused_steps(), kSteps / 2);
  EXPECT_TRUE(test::bitwise_equal(test::state_by_id(quiet), test::state_by_id(watched)));
  EXPECT_TRUE(test::bitwise_equal(quiet.wall_force(0), watched.wall_force(0)));
  EXPECT_TRUE(test::bitwise_equal(quiet.cylinder_force(), watched.cylinder_force()));
  // And the former lid grains move freely after the change.
  const Particles &p = quiet.particles();
  std::size_t freed = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] == 1 && p.vx[i] != 0.004 && p.wy[i] != 0.0)
      ++freed;
  EXPECT_GT(freed, 0u);
}

TEST(StepObservers, PairForcesAreThereOnlyForStepsThatKeepThem) {
  Simulation sim = slab_with_lid();
  const auto count = [&] {
    std::int64_t n = 0;
    sim.for_each_pair_contact([&](std::size_t, std::size_t, const double *, const double *f) {
      n += (f[0] != 0 || f[1] != 0 || f[2] != 0) ? 1 : 0;
    });
    return n;
  };
  EXPECT_EQ(count(), sim.pair_contacts()); // kept by default, also for the initial forces
  sim.keep_pair_forces(false);
  sim.step();
  EXPECT_THROW(count(), std::logic_error);
  sim.keep_pair_forces(true);
  sim.step();
  EXPECT_GT(sim.pair_contacts(), 0);
  EXPECT_EQ(count(), sim.pair_contacts());
  sim.keep_pair_forces(false);
  sim.step();
  EXPECT_THROW(count(), std::logic_error);
}

// A step drifts its grains inside the pair pass when the skin test's bound says the list stays
// valid (Simulation::step); otherwise it drifts them all first. Both must give the same bits
// and rebuild at the same steps, with lid grains and a wall fast enough to force rebuilds.
TEST(StepObservers, DriftingInsideThePairPassChangesNothing) {
  const auto make = [] {
    Simulation sim = slab_with_lid();
    sim.walls()[0].vx = 0.3;
    return sim;
  };
  // `fused` measures the displacements every 8 steps (the default) and trusts the bound in
  // between, `measured` every step, `apart` never drifts inside the pass.
  Simulation fused = make(), measured = make(), apart = make();
  measured.measure_drift_every(1);
  apart.fuse_drift(false);
  for (std::int64_t k = 1; k <= kSteps; ++k) {
    fused.step();
    measured.step();
    apart.step();
    ASSERT_EQ(fused.rebuilds(), apart.rebuilds()) << "step " << k;
    ASSERT_EQ(measured.rebuilds(), apart.rebuilds()) << "step " << k;
  }
  EXPECT_GT(fused.rebuilds(), 5);
  EXPECT_EQ(apart.fused_steps(), 0);
  EXPECT_GT(fused.fused_steps(), kSteps * 3 / 4);
  // The first step (no last drift to bound the next one) and every step that rebuilds drift
  // first (rebuilds() counts the build at construction too).
  EXPECT_LE(measured.fused_steps(), kSteps - 1 - (measured.rebuilds() - 1));
  // The looser bound between measurements costs few steps apart (here at most one a rebuild).
  EXPECT_LE(fused.fused_steps(), measured.fused_steps());
  EXPECT_GE(fused.fused_steps(), measured.fused_steps() - (fused.rebuilds() - 1));
  for (const Simulation *twin : {&fused, &measured}) {
    EXPECT_TRUE(test::bitwise_equal(test::state_by_id(*twin), test::state_by_id(apart)));
    EXPECT_TRUE(test::bitwise_equal(twin->wall_force(0), apart.wall_force(0)));
    EXPECT_TRUE(test::bitwise_equal(twin->cylinder_force(), apart.cylinder_force()));
  }
}

// Edits through edit_particles() keep the grains; a change of their number is refused with a
// message naming the right calls, not carried out with springs attached to the wrong rows.
TEST(StepObservers, AnEditThatChangesTheGrainCountIsRefused) {
  Simulation sim = slab_with_lid();
  sim.run(20);
  Particles &p = sim.edit_particles();
  p.resize(p.size() - 1);
  try {
    sim.particles_changed();
    FAIL() << "a changed grain count was accepted";
  } catch (const std::invalid_argument &e) {
    EXPECT_NE(std::string(e.what()).find("remove_particles"), std::string::npos) << e.what();
  }
}

} // namespace
} // namespace granlift
