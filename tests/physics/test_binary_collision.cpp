// Binary collisions (physics.md §6 rows "restitution, head-on" and "momentum"): a head-on impact
// on another grain, on a plane wall (bottom and top) and on the cylinder rebounds with e = 0.6
// at every impact speed, and an isolated pair conserves its linear momentum.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

enum class Target { grain, bottom_wall, top_wall, cylinder };

std::string name_of(Target t) {
  switch (t) {
  case Target::grain: return "Grain";
  case Target::bottom_wall: return "BottomWall";
  case Target::top_wall: return "TopWall";
  case Target::cylinder: return "Cylinder";
  }
  return "?";
}

struct Impact {
  ContactEvent event;
  double approach, rebound; // normal relative speeds before and after [m/s]
};

// Head-on impact at relative normal speed v, dt = t_c/50 (t_c of physics.md §6 for the contact
// type at that speed), no gravity. The rebound is read 20 steps after the engine reports the
// contact over.
Impact head_on(Target target, double v) {
  const Material mat;
  const double d = mat.diameter, r = 0.5 * d;
  const Effective eff = target == Target::grain ? grain_grain(mat) : grain_wall(mat);
  const double dt = hertz_contact_time(mat, eff, v) / 50.0;
  const double gap = 3.0 * v * dt;
  SimulationSetup setup = quiet_setup(mat, make_box(12e-3, 6e-3, 12e-3), dt);
  Particles p;
  Vec3 n{}; // unit normal from the target into the moving grain
  std::function<double(const Simulation &)> overlap;
  std::function<bool(const Simulation &)> in_contact;
  switch (target) {
  case Target::grain: {
    // Grain 1 at rest, grain 2 approaching along a generic direction n.
    n = (1.0 / std::sqrt(6.0)) * Vec3{1.0, 1.0, 2.0};
    const Vec3 c{6e-3, 3e-3, 6e-3};
    add_grain(p, 1, c, {}, {}, mat);
    add_grain(p, 2, c + (d + gap) * n, -v * n, {}, mat);
    overlap = [d](const Simulation &s) {
      const Vec3 a = grain(s, 2).x, b = grain(s, 1).x;
      const Box &box = s.setup().box;
      const Vec3 sep{box.min_image(0, a.x - b.x), box.min_image(1, a.y - b.y), a.z - b.z};
      return d - norm(sep);
    };
    in_contact = [](const Simulation &s) { return s.pair_contacts() > 0; };
    break;
  }
  case Target::bottom_wall:
    n = {0, 0, 1};
    setup.walls.push_back(PlaneWall{1e-3, true});
    add_grain(p, 2, {3e-3, 3e-3, 1e-3 + r + gap}, -v * n, {}, mat);
    overlap = [r](const Simulation &s) { return r - (grain(s, 2).x.z - 1e-3); };
    in_contact = [](const Simulation &s) { return s.wall_contacts(0) > 0; };
    break;
  case Target::top_wall:
    n = {0, 0, -1};
    setup.walls.push_back(PlaneWall{1e-3, true}); // a bystander: never touched
    setup.walls.push_back(PlaneWall{11e-3, false});
    add_grain(p, 2, {3e-3, 3e-3, 11e-3 - r - gap}, -v * n, {}, mat);
    overlap = [r](const Simulation &s) { return r - (11e-3 - grain(s, 2).x.z); };
    in_contact = [](const Simulation &s) { return s.wall_contacts(1) > 0; };
    break;
  case Target::cylinder: {
    // Cylinder along y; the grain comes in along a direction in the xz-plane, 30 deg from +x.
    const double R = 2e-3;
    const double cx = 5e-3, cz = 5e-3;
    setup.cylinder = Cylinder{cx, cz, R};
    n = {std::cos(std::numbers::pi / 6), 0, std::sin(std::numbers::pi / 6)};
    add_grain(p, 2, Vec3{cx, 3e-3, cz} + (R + r + gap) * n, -v * n, {}, mat);
    overlap = [r, R, cx, cz](const Simulation &s) {
      const Vec3 x = grain(s, 2).x;
      return R + r - std::hypot(x.x - cx, x.z - cz);
    };
    in_contact = [](const Simulation &s) { return s.cylinder_contacts() > 0; };
    break;
  }
  }
  Simulation sim(setup, std::move(p));
  auto rel_normal_velocity = [&](const Simulation &s) {
    const Vec3 v2 = grain(s, 2).v;
    const Vec3 v1 = target == Target::grain ? grain(s, 1).v : Vec3{};
    return dot(v2 - v1, n);
  };
  Impact out;
  out.approach = -rel_normal_velocity(sim);
  out.event = run_through_contact(sim, overlap, in_contact, 100000);
  sim.run(20);
  out.rebound = rel_normal_velocity(sim);
  return out;
}

class Restitution : public ::testing::TestWithParam<std::tuple<Target, double>> {};

// physics.md §6 "restitution, head-on": rebound / approach speed = e = 0.6 for every impact
// speed, normal force not clamped; 0.5 % at 0.01, 0.1 and 1 m/s with dt <= t_c/50.
TEST_P(Restitution, HeadOnReboundIsE) {
  const auto [target, v] = GetParam();
  const Impact imp = head_on(target, v);
  ASSERT_TRUE(imp.event.began && imp.event.ended);
  EXPECT_EQ(imp.event.disagreements, 0);
  EXPECT_NEAR(imp.approach, v, 1e-12 * v);
  const double e = imp.rebound / imp.approach;
  EXPECT_NEAR(e, 0.6, 0.005 * 0.6) << name_of(target) << " at " << v << " m/s";
  report("e " + name_of(target), v, e);
}

INSTANTIATE_TEST_SUITE_P(AllTargetsAndSpeeds, Restitution,
                         ::testing::Combine(::testing::Values(Target::grain, Target::bottom_wall,
                                                              Target::top_wall, Target::cylinder),
                                            ::testing::Values(0.01, 0.1, 1.0)),
                         [](const ::testing::TestParamInfo<Restitution::ParamType> &info) {
                           const double v = std::get<1>(info.param);
                           return name_of(std::get<0>(info.param)) + "_" +
                                  (v == 0.01  ? "0p01"
                                   : v == 0.1 ? "0p1"
                                              : "1") +
                                  "mps";
                         });

// physics.md §6 "momentum": an isolated pair keeps its total linear momentum to round-off
// (relative 1e-12), here through an oblique impact of two spinning grains of unequal speed, so
// that normal, tangential (sticking and sliding) and damping forces all act; checked at every
// step.
TEST(Momentum, IsolatedPairConservesLinearMomentum) {
  const Material mat;
  const double d = mat.diameter;
  const double dt = hertz_contact_time(mat, grain_grain(mat), 0.5) / 50.0;
  Particles p;
  add_grain(p, 1, {4e-3, 3e-3, 5e-3}, {0.3, 0.05, -0.02}, {40, -25, 70}, mat);
  add_grain(p, 2, {4e-3 + 0.9 * d, 3e-3 + 0.4 * d, 5e-3 + 0.35 * d}, {-0.2, -0.1, 0.03},
            {-30, 60, 10}, mat);
  Simulation sim(quiet_setup(mat, make_box(12e-3, 6e-3, 10e-3), dt), std::move(p));
  auto momentum = [](const Simulation &s) {
    const GrainState a = grain(s, 1), b = grain(s, 2);
    return a.mass * a.v + b.mass * b.v;
  };
  const Vec3 p0 = momentum(sim);
  const Vec3 v1_0 = grain(sim, 1).v;
  double worst = 0.0;
  std::int64_t contact_steps = 0;
  for (int s = 0; s < 400; ++s) {
    sim.step();
    contact_steps += sim.pair_contacts();
    worst = std::max(worst, norm(momentum(sim) - p0) / norm(p0));
  }
  ASSERT_GT(contact_steps, 20);                 // they did collide...
  EXPECT_EQ(sim.pair_contacts(), 0);            // ...and separated
  EXPECT_GT(norm(grain(sim, 1).v - v1_0), 0.1); // with a real exchange of momentum
  EXPECT_LT(worst, 1e-12);
  report("momentum max relative change", 0.5, worst);
}

} // namespace
} // namespace granlift
