// Slide to roll on a plane (physics.md §6 row "slide to roll on a plane"): a sphere resting on
// a PlaneWall under gravity, launched sliding at v0 without spin, decelerates by mu g while its
// spin grows by (5/2) mu g / r, and rolls at (5/7) v0 from t = 2 v0 / (7 mu g) on.
#include <cmath>

#include <gtest/gtest.h>

#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

class SlideToRoll : public ::testing::TestWithParam<double> {};

// Placed at its static Hertz overlap delta_eq = (m g / kn*)^(2/3) (grain-wall kn* of physics.md §2)
// with vx = v0, no spin, dt = 1e-5 s (physics.md §2 default). References, all 1 % (physics.md §6):
//  - while sliding (at 0.9 t_roll): v = v0 - mu g t and w r = (5/2) mu g t;
//  - well after t_roll = 2 v0 / (7 mu g) (at 4 t_roll): v = (5/7) v0 and w r = v.
TEST_P(SlideToRoll, EndsRollingAtFiveSeventhsOfLaunchSpeed) {
  const double v0 = GetParam();
  const Material mat;
  const double r = 0.5 * mat.diameter, g = 9.81, mu = mat.friction, m = grain_mass(mat);
  const double delta_eq = std::pow(m * g / ref_kn_star(mat, grain_wall(mat)), 2.0 / 3.0);
  const double wall = 1e-3, dt = 1e-5;
  SimulationSetup setup = quiet_setup(mat, make_box(6e-3, 6e-3, 6e-3), dt);
  setup.gravity = {0.0, 0.0, -g};
  setup.walls.push_back(PlaneWall{wall, true});
  Particles p;
  add_grain(p, 1, {3e-3, 3e-3, wall + r - delta_eq}, {v0, 0, 0}, {}, mat);
  Simulation sim(setup, std::move(p));

  const double t_roll = 2.0 * v0 / (7.0 * mu * g);
  // Sliding phase.
  sim.run(std::llround(0.9 * t_roll / dt));
  {
    const double t = sim.time();
    const GrainState s = grain(sim, 1);
    EXPECT_EQ(sim.wall_contacts(0), 1);
    const double v_ref = v0 - mu * g * t, wr_ref = 2.5 * mu * g * t;
    EXPECT_NEAR(s.v.x, v_ref, 0.01 * v_ref) << "t = " << t;
    EXPECT_NEAR(s.w.y * r, wr_ref, 0.01 * wr_ref) << "t = " << t;
    EXPECT_GT(s.v.x - s.w.y * r, 0.05 * v0); // still clearly sliding
    report("sliding v / (v0 - mu g t)", v0, s.v.x / v_ref);
    report("sliding w r / ((5/2) mu g t)", v0, s.w.y * r / wr_ref);
  }
  // Rolling, long after the transition.
  sim.run(std::llround(4.0 * t_roll / dt) - sim.step_count());
  const GrainState s = grain(sim, 1);
  const double v_roll = 5.0 / 7.0 * v0;
  EXPECT_EQ(sim.wall_contacts(0), 1);
  EXPECT_NEAR(s.v.x, v_roll, 0.01 * v_roll);
  EXPECT_NEAR(s.w.y * r, s.v.x, 0.01 * s.v.x);
  EXPECT_NEAR(s.v.y, 0.0, 1e-12);
  EXPECT_NEAR(s.v.z, 0.0, 1e-3 * v0);
  report("rolling v / (5/7 v0)", v0, s.v.x / v_roll);
  report("rolling w r / v", v0, s.w.y * r / s.v.x);
}

INSTANTIATE_TEST_SUITE_P(LaunchSpeeds, SlideToRoll, ::testing::Values(0.1, 0.5),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return info.param == 0.1 ? std::string("0p1mps") : std::string("0p5mps");
                         });

} // namespace
} // namespace granlift
