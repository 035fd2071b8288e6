// Blow-up detection (Simulation::inspect, check_sound): a sound state passes; a non-finite
// velocity, a grain through a wall, a grain faster than the speed limit and an overlap above the
// limit are each named with the step, the id and the position; the warning past
// checks.warn_overlap_d is given once; the checks fall on a fixed grid of steps.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/core/box.hpp"
#include "granlift/io/config.hpp"
#include "granlift/run_control.hpp"
#include "granlift/simulation.hpp"

namespace granlift {
namespace {

constexpr double d = 1.5e-3;

Simulation two_grains(double gap, double z = 5e-3) {
  SimulationSetup s;
  s.box = make_box(0.02, 0.02, 0.02);
  s.gravity = {0, 0, 0};
  s.walls = {PlaneWall{0.0, true, 0.0, 0.0}};
  s.cylinder = Cylinder{0.015, 0.015, 1e-3};
  Particles p;
  const double zero[3] = {0, 0, 0};
  const double a[3] = {5e-3, 5e-3, z}, b[3] = {5e-3 + d + gap, 5e-3, z};
  p.push_back(7, a, zero, zero, d, 2500.0);
  p.push_back(9, b, zero, zero, d, 2500.0);
  return Simulation(s, p);
}

TEST(BlowUp, ASoundStatePasses) {
  EXPECT_FALSE(two_grains(1e-5).inspect(0.1).failure);
  EXPECT_FALSE(two_grains(-0.05 * d).inspect(0.1).failure) << "5 % overlap, limit 10 %";
}

TEST(BlowUp, AnOverlapAboveTheLimitIsNamed) {
  const auto what = two_grains(-0.2 * d).inspect(0.1).failure;
  ASSERT_TRUE(what);
  EXPECT_NE(what->find("overlap 0.2"), std::string::npos) << *what;
  EXPECT_NE(what->find("grain 7"), std::string::npos) << *what;
  EXPECT_NE(what->find("grain 9"), std::string::npos) << *what;
  EXPECT_NE(what->find("step 0"), std::string::npos) << *what;
}

TEST(BlowUp, AGrainSunkIntoTheFloorOrTheCylinderIsNamed) {
  const auto floor = two_grains(1e-3, 0.3 * d).inspect(0.1).failure; // 0.2 d into the floor
  ASSERT_TRUE(floor);
  EXPECT_NE(floor->find("wall 0"), std::string::npos) << *floor;
  Simulation sim = two_grains(1e-3);
  sim.edit_particles().x[0] = 0.015 - 1e-3, sim.edit_particles().z[0] = 0.015;
  sim.particles_changed();
  const auto cyl = sim.inspect(0.1).failure;
  ASSERT_TRUE(cyl);
  EXPECT_NE(cyl->find("cylinder"), std::string::npos) << *cyl;
}

TEST(BlowUp, ANonFiniteVelocityOrAGrainOutOfTheBoxIsNamed) {
  Simulation sim = two_grains(1e-3);
  sim.edit_particles().vz[1] = std::numeric_limits<double>::quiet_NaN();
  const auto nan = sim.inspect(0.1).failure;
  ASSERT_TRUE(nan);
  EXPECT_NE(nan->find("non-finite"), std::string::npos) << *nan;
  EXPECT_NE(nan->find("grain 9"), std::string::npos) << *nan;

  Simulation out = two_grains(1e-3);
  out.edit_particles().z[0] = 0.03; // above the box
  const auto left = out.inspect(0.1).failure;
  ASSERT_TRUE(left);
  EXPECT_NE(left->find("left the box"), std::string::npos) << *left;
  EXPECT_NE(left->find("grain 7"), std::string::npos) << *left;
}

TEST(BlowUp, TheDefaultLimitsLetDenseContactsPassAndStopGrainsPassingThroughEachOther) {
  const ChecksSection checks;
  EXPECT_EQ(checks.max_overlap_d, kOverlapLimit);
  EXPECT_EQ(kOverlapLimit, 0.5);
  const StateReport dense = two_grains(-0.15 * d).inspect(checks.max_overlap_d);
  EXPECT_FALSE(dense.failure);
  EXPECT_NEAR(dense.peak_overlap, 0.15, 1e-9);
  EXPECT_NE(dense.peak_contact.find("grain 7"), std::string::npos) << dense.peak_contact;
  const auto through = two_grains(-0.6 * d).inspect(checks.max_overlap_d).failure;
  ASSERT_TRUE(through);
  EXPECT_NE(through->find("overlap 0.6"), std::string::npos) << *through;
  EXPECT_NE(through->find("passing through each other"), std::string::npos) << *through;
  // The deepest contact is the one named, not the first found.
  Simulation sim = two_grains(1e-3, 0.45 * d); // 0.05 d into the floor, 0.0 between the grains
  EXPECT_NEAR(sim.inspect(0.5).peak_overlap, 0.05, 1e-9);
  EXPECT_NE(sim.inspect(0.5).peak_contact.find("wall 0"), std::string::npos);
}

TEST(BlowUp, AGrainFasterThanAnyContactCanStopIsNamed) {
  Simulation sim = two_grains(1e-3);
  const double limit = sim.inspect(kOverlapLimit).speed_limit;  // 21.2 m/s (test_blow_up_criteria)
  EXPECT_GT(limit, 20.0);
  EXPECT_LT(limit, 23.0);
  sim.edit_particles().vx[1] = 0.9 * limit;
  EXPECT_FALSE(sim.inspect(kOverlapLimit).failure);
  EXPECT_NEAR(sim.inspect(kOverlapLimit).max_speed, 0.9 * limit, 1e-9 * limit);
  sim.edit_particles().vx[1] = 1.1 * limit;
  const auto fast = sim.inspect(kOverlapLimit).failure;
  ASSERT_TRUE(fast);
  EXPECT_NE(fast->find("grain 9"), std::string::npos) << *fast;
  EXPECT_NE(fast->find("faster than"), std::string::npos) << *fast;
  EXPECT_NE(fast->find("energy from no physical source"), std::string::npos) << *fast;
}

TEST(BlowUp, ADeepContactIsWarnedOnceAndRecordedAndTheRunGoesOn) {
  ChecksSection checks;
  const Simulation sim = two_grains(-0.15 * d);
  HealthRecord record;
  const auto first = check_sound(sim, checks, "no-checkpoint.h5", &record);
  ASSERT_TRUE(first);
  EXPECT_NE(first->find("step 0:"), std::string::npos) << *first;
  EXPECT_NE(first->find("0.15 of the smaller diameter"), std::string::npos) << *first;
  EXPECT_NE(first->find("checks.warn_overlap_d"), std::string::npos) << *first;
  EXPECT_TRUE(record.warned_overlap);
  EXPECT_NEAR(record.peak_overlap, 0.15, 1e-9);
  EXPECT_EQ(record.peak_step, 0);
  EXPECT_FALSE(check_sound(sim, checks, "no-checkpoint.h5", &record)) << "warned twice";
  // Without a record (the check before a checkpoint): no warning, nothing kept.
  EXPECT_FALSE(check_sound(sim, checks, "no-checkpoint.h5"));
  // Below the warning level: none.
  HealthRecord calm;
  EXPECT_FALSE(check_sound(two_grains(-0.05 * d), checks, "no-checkpoint.h5", &calm));
  EXPECT_NEAR(calm.peak_overlap, 0.05, 1e-9);
  // Past the stop: BlowUp, naming the missing checkpoint and the time step.
  checks.max_overlap_d = 0.1;
  try {
    check_sound(sim, checks, "no-checkpoint.h5", &calm);
    FAIL() << "no blow-up";
  } catch (const BlowUp &e) {
    EXPECT_NE(std::string(e.what()).find("not written yet"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("of the Rayleigh time"), std::string::npos) << e.what();
  }
}

TEST(BlowUp, ChecksFallOnAFixedGridOfStepsWhereverTheRunResumed) {
  // Check points every 30 steps, checks every 200: the first check point of each window.
  std::vector<std::int64_t> checked;
  std::int64_t last = 0;
  for (std::int64_t step = 30; step <= 900; step += 30)
    if (check_due(step, last, 200)) checked.push_back(step), last = step;
  EXPECT_EQ(checked, (std::vector<std::int64_t>{210, 420, 600, 810}));
  // Resumed from a checkpoint written at step 480 (last = 480): the same checks after it.
  std::vector<std::int64_t> resumed;
  last = 480;
  for (std::int64_t step = 510; step <= 900; step += 30)
    if (check_due(step, last, 200)) resumed.push_back(step), last = step;
  EXPECT_EQ(resumed, (std::vector<std::int64_t>{600, 810}));
}

} // namespace
} // namespace granlift
