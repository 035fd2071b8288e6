// Blow-up detection (Simulation::find_blow_up): a sound state passes; a non-finite velocity, a
// grain through a wall and an overlap above the limit are each named with the step, the id
// and the position.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "granlift/core/box.hpp"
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

} // namespace
} // namespace granlift
