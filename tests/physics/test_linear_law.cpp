// The linear spring-dashpot law (material.contact_law = "linear", physics.md §2.10): a head-on
// impact on another grain and on a plane wall lasts the set contact time t_c and rebounds with
// the set restitution e, at every impact speed (the law's closed forms: a damped harmonic
// contact, kn = m* (pi^2 + ln^2 e) / t_c^2, gamma_n = -2 m* ln e / t_c); and the blow-up check's
// speed limit is the linear one.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

Material linear_material() {
  Material m;
  m.law = ContactLaw::linear;
  m.contact_time = 2e-4;
  return m;
}

struct Impact {
  ContactEvent event;
  double approach, rebound;
};

// Head-on at speed v on a grain at rest (n along z) or on the bottom plane, dt = t_c / 400.
Impact head_on(bool on_wall, double v) {
  const Material mat = linear_material();
  const double d = mat.diameter, r = 0.5 * d, dt = mat.contact_time / 400.0;
  const double gap = 3.0 * v * dt;
  SimulationSetup setup = quiet_setup(mat, make_box(12e-3, 6e-3, 12e-3), dt);
  Particles p;
  const Vec3 n{0, 0, 1};
  if (on_wall) {
    setup.walls.push_back(PlaneWall{1e-3, true});
    add_grain(p, 2, {3e-3, 3e-3, 1e-3 + r + gap}, -v * n, {}, mat);
  } else {
    add_grain(p, 1, {6e-3, 3e-3, 4e-3}, {}, {}, mat);
    add_grain(p, 2, {6e-3, 3e-3, 4e-3 + d + gap}, -v * n, {}, mat);
  }
  Simulation sim(setup, std::move(p));
  const auto overlap = [&](const Simulation &s) {
    return on_wall ? r - (grain(s, 2).x.z - 1e-3) : d - (grain(s, 2).x.z - grain(s, 1).x.z);
  };
  const auto in_contact = [&](const Simulation &s) {
    return on_wall ? s.wall_contacts(0) > 0 : s.pair_contacts() > 0;
  };
  const auto normal_speed = [&](const Simulation &s) {
    return dot(grain(s, 2).v - (on_wall ? Vec3{} : grain(s, 1).v), n);
  };
  Impact out;
  out.approach = -normal_speed(sim);
  out.event = run_through_contact(sim, overlap, in_contact, 100000);
  sim.run(5);
  out.rebound = normal_speed(sim);
  return out;
}

class LinearImpact : public ::testing::TestWithParam<std::tuple<bool, double>> {};

// e and t_c at 0.01, 0.1 and 1 m/s: 0.3 % (e) and 0.2 % (t_c). The law itself has no speed in it;
// what remains is the step's first-order error: e within 0.6 % at dt = t_c / 100, 0.16 % at
// t_c / 400 (measured), t_c within 0.06 %.
TEST_P(LinearImpact, LastsTheContactTimeAndReboundsWithEAtEverySpeed) {
  const auto [on_wall, v] = GetParam();
  const Material mat = linear_material();
  const Impact imp = head_on(on_wall, v);
  ASSERT_TRUE(imp.event.began && imp.event.ended);
  EXPECT_EQ(imp.event.disagreements, 0);
  const double e = imp.rebound / imp.approach;
  EXPECT_NEAR(e, mat.restitution, 0.003 * mat.restitution) << (on_wall ? "wall" : "grain");
  EXPECT_NEAR(imp.event.duration(), mat.contact_time, 0.002 * mat.contact_time);
  report(std::string("linear e ") + (on_wall ? "wall" : "grain"), v, e);
  report(std::string("linear t_c / set ") + (on_wall ? "wall" : "grain"), v,
         imp.event.duration() / mat.contact_time);
}

INSTANTIATE_TEST_SUITE_P(GrainAndWall, LinearImpact,
                         ::testing::Combine(::testing::Bool(), ::testing::Values(0.01, 0.1, 1.0)),
                         [](const ::testing::TestParamInfo<LinearImpact::ParamType> &info) {
                           const double v = std::get<1>(info.param);
                           return std::string(std::get<0>(info.param) ? "Wall_" : "Grain_") +
                                  (v == 0.01 ? "0p01" : v == 0.1 ? "0p1" : "1") + "mps";
                         });

// The coefficients are the closed forms, and the impact speed reaching an overlap delta is the
// linear one (1/2 m* v^2 = 1/2 kn delta^2).
TEST(LinearLaw, CoefficientsAndSpeedLimitAreTheLinearClosedForms) {
  const Material mat = linear_material();
  const double m = sphere_mass(mat.diameter, mat.density), l = std::log(mat.restitution);
  const TableI t = table_one(mat);
  const double pi2 = std::numbers::pi * std::numbers::pi;
  EXPECT_DOUBLE_EQ(t.grain_grain.kn_star, 0.5 * m * (pi2 + l * l) / (2e-4 * 2e-4));
  EXPECT_DOUBLE_EQ(t.grain_wall.kn_star, m * (pi2 + l * l) / (2e-4 * 2e-4));
  EXPECT_DOUBLE_EQ(t.grain_grain.gn_star, -2.0 * 0.5 * m * l / 2e-4);
  EXPECT_DOUBLE_EQ(t.grain_grain.kt_star, 2.0 / 7.0 * t.grain_grain.kn_star);
  EXPECT_DOUBLE_EQ(t.grain_grain.gt_star, 0.5 * t.grain_grain.gn_star);
  const double delta = 0.5 * mat.diameter;
  EXPECT_DOUBLE_EQ(impact_speed_for_overlap(t.grain_grain, 0.5 * m, delta, ContactLaw::linear),
                   delta * std::sqrt(t.grain_grain.kn_star / (0.5 * m)));
}

} // namespace
} // namespace granlift
