// Rolling resistance (material.rolling_friction mu_r, physics.md §2.11): a sphere rolling on a
// plane under gravity decelerates at (5/7) mu_r g until it stops (the torque at its cap
// mu_r r m g, the tangential spring keeping it rolling); on a slope of tan(theta) below mu_r
// it is held (the rolling spring carries r m g sin(theta), at the springs' static displacement), above it rolls down at
// (5/7) g (sin(theta) - mu_r cos(theta)); without mu_r at (5/7) g sin(theta). Between two grains
// the rolling torques are opposite and at most mu_r R* |Fn|.
#include <cmath>

#include <gtest/gtest.h>

#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

constexpr double kG = 9.81, kWall = 1e-3, kDt = 1e-5;

Material rolling_material(double mu_r) {
  Material m;
  m.rolling_friction = mu_r;
  return m;
}

// One grain resting on the bottom plane at its static Hertz overlap, gravity tilted by theta
// about y (the slope's downhill direction +x), launched at v0 along +x rolling (w_y r = v0).
Simulation grain_on_plane(const Material &mat, double theta, double v0) {
  const double r = 0.5 * mat.diameter, m = grain_mass(mat);
  const double fn = m * kG * std::cos(theta);
  const double delta_eq = std::pow(fn / ref_kn_star(mat, grain_wall(mat)), 2.0 / 3.0);
  SimulationSetup setup = quiet_setup(mat, make_box(40e-3, 6e-3, 6e-3), kDt);
  setup.gravity = {kG * std::sin(theta), 0.0, -kG * std::cos(theta)};
  setup.walls.push_back(PlaneWall{kWall, true});
  Particles p;
  add_grain(p, 1, {3e-3, 3e-3, kWall + r - delta_eq}, {v0, 0, 0}, {0, v0 / r, 0}, mat);
  return Simulation(setup, std::move(p));
}

class RollingOnAPlane : public ::testing::TestWithParam<double> {};

// mu_r = 0.1, launched rolling at v0: the dashpot alone puts the torque at its cap from the
// first step, so the force and the torque are constant and the step integrates them exactly: at
// a quarter, half and 0.9 of t_stop = 7 v0 / (5 mu_r g), v = v0 - (5/7) mu_r g t and w r = v
// within 1e-6 v0 (measured: 1e-9). After t_stop it lies still (|v| below 1e-3 v0) where the
// rolling spring, at its cap u_c = mu_r Fn / kr = delta / (2.25 mu_r) when the grain stops,
// lets it back: x = v0^2 / (2 a) - u_c, within 0.1 u_c (0.013 % of the distance at 0.05 m/s).
TEST_P(RollingOnAPlane, DeceleratesAtFiveSeventhsOfMuRTimesGAndStops) {
  const double v0 = GetParam(), mu_r = 0.1;
  const Material mat = rolling_material(mu_r);
  const double r = 0.5 * mat.diameter, decel = 5.0 / 7.0 * mu_r * kG;
  const double t_stop = v0 / decel;
  Simulation sim = grain_on_plane(mat, 0.0, v0);
  for (const double at : {0.25, 0.5, 0.9}) {
    sim.run(std::llround(at * t_stop / kDt) - sim.step_count());
    const GrainState s = grain(sim, 1);
    const double v_ref = v0 - decel * sim.time();
    EXPECT_EQ(sim.wall_contacts(0), 1);
    EXPECT_NEAR(s.v.x, v_ref, 1e-6 * v0) << "t / t_stop = " << at;
    EXPECT_NEAR(s.w.y * r, s.v.x, 1e-6 * v0) << "rolling, not sliding, at t / t_stop = " << at;
    report("rolling v / (v0 - 5/7 mu_r g t)", at, s.v.x / v_ref);
  }
  sim.run(std::llround(1.5 * t_stop / kDt) - sim.step_count());
  const GrainState s = grain(sim, 1);
  EXPECT_EQ(sim.wall_contacts(0), 1);
  EXPECT_LT(std::abs(s.v.x), 1e-3 * v0) << "still moving after t_stop";
  EXPECT_LT(std::abs(s.w.y * r), 1e-3 * v0);
  const double delta = std::pow(grain_mass(mat) * kG / ref_kn_star(mat, grain_wall(mat)), 2.0 / 3.0);
  const double u_cap = delta / (2.25 * mu_r), x_ref = v0 * v0 / (2.0 * decel) - u_cap;
  report("x travelled / (v0^2 / (2 a) - u_c)", v0, (s.x.x - 3e-3) / x_ref);
  EXPECT_NEAR(s.x.x - 3e-3, x_ref, 0.1 * u_cap);
}

INSTANTIATE_TEST_SUITE_P(LaunchSpeeds, RollingOnAPlane, ::testing::Values(0.05, 0.2),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return info.param == 0.05 ? std::string("0p05mps")
                                                     : std::string("0p2mps");
                         });

// On a slope of tan(theta) = 0.5 mu_r, released at rest (the damped spring's first overshoot,
// 37 % at 0.3 of critical, stays below the cap: at 0.8 mu_r it reaches it and the grain rolls a
// little further before it holds, 1.4 times as far): after 0.2 s (18 periods of the rolling
// mode) the grain is still (|v|, |w r| < 1e-9 m/s) where its springs
// hold it: the rolling spring carries Fr = m g sin(theta) (the torque balancing the friction's),
// the tangential one Ft = m g sin(theta), so the centre has moved x = m g sin(theta) (1 / kr +
// 1 / kt), kr = 2.25 mu_r^2 kn* sqrt(delta), kt = kt* sqrt(delta) (within 1e-6: a static
// equilibrium, its oscillation damped by e^-33; measured 1e-9).
TEST(RollingOnASlope, BelowTheAngleMuRHoldsTheGrainOnItsSprings) {
  const double mu_r = 0.1, theta = std::atan(0.5 * mu_r);
  const Material mat = rolling_material(mu_r);
  const double r = 0.5 * mat.diameter, m = grain_mass(mat);
  Simulation sim = grain_on_plane(mat, theta, 0.0);
  sim.run(std::llround(0.2 / kDt));
  const GrainState s = grain(sim, 1);
  EXPECT_EQ(sim.wall_contacts(0), 1);
  EXPECT_LT(std::abs(s.v.x), 1e-9);
  EXPECT_LT(std::abs(s.w.y * r), 1e-9);
  // The springs' static displacement on a slope of angle t.
  const auto static_displacement = [&](double t) {
    const double kn_star = ref_kn_star(mat, grain_wall(mat));
    const double sqrt_delta = std::pow(m * kG * std::cos(t) / kn_star, 1.0 / 3.0);
    const double kr = 2.25 * mu_r * mu_r * kn_star * sqrt_delta;
    const double kt = ref_kt_star(mat, grain_wall(mat)) * sqrt_delta;
    return m * kG * std::sin(t) * (1.0 / kr + 1.0 / kt);
  };
  const double x_ref = static_displacement(theta);
  EXPECT_NEAR(s.x.x - 3e-3, x_ref, 1e-6 * x_ref);
  report("held on tan(theta) = 0.5 mu_r: x moved / (m g sin (1/kr + 1/kt))", theta,
         (s.x.x - 3e-3) / x_ref);
  // Nearer the angle (0.8 mu_r) it is held too, but beyond its springs' static displacement
  // there: the first overshoot reached the cap and it rolled a little (measured 1.4 times the
  // static value).
  const double theta_near = std::atan(0.8 * mu_r);
  Simulation near = grain_on_plane(mat, theta_near, 0.0);
  near.run(std::llround(0.2 / kDt));
  const double x_near = grain(near, 1).x.x - 3e-3, static_near = static_displacement(theta_near);
  EXPECT_LT(std::abs(grain(near, 1).v.x), 1e-9);
  EXPECT_GT(x_near, 1.1 * static_near) << "rolled at the cap before it held";
  EXPECT_LT(x_near, 2.0 * static_near);
  report("held on tan(theta) = 0.8 mu_r: x moved / its static value", 0.8, x_near / static_near);
}

// Above the angle (tan(theta) = 1.25 mu_r), and with no rolling resistance: released at rest,
// the grain rolls down (w r = v) at a = (5/7) g (sin(theta) - mu_r cos(theta)), measured between
// 0.05 and 0.1 s (after the rolling spring's elastic start, about 2 ms), within 1e-6 (constant
// force and torque from then on; measured 1e-9).
TEST(RollingOnASlope, AboveTheAngleItRollsDownAtTheReducedAcceleration) {
  const double theta = std::atan(0.125);
  for (const double mu_r : {0.1, 0.0}) {
    const Material mat = rolling_material(mu_r);
    const double r = 0.5 * mat.diameter;
    Simulation sim = grain_on_plane(mat, theta, 0.0);
    sim.run(std::llround(0.05 / kDt));
    const double v1 = grain(sim, 1).v.x, t1 = sim.time();
    sim.run(std::llround(0.05 / kDt));
    const GrainState s = grain(sim, 1);
    const double a = 5.0 / 7.0 * kG * (std::sin(theta) - mu_r * std::cos(theta));
    const double a_run = (s.v.x - v1) / (sim.time() - t1);
    EXPECT_EQ(sim.wall_contacts(0), 1);
    EXPECT_NEAR(a_run, a, 1e-6 * a) << "mu_r = " << mu_r;
    EXPECT_NEAR(s.w.y * r, s.v.x, 1e-6 * s.v.x) << "mu_r = " << mu_r;
    report("down the slope a / (5/7 g (sin - mu_r cos))", mu_r, a_run / a);
  }
}

// Two grains pressed together (overlap 1e-3 d, no gravity) and spun against each other about
// y: the contact point is at rest (no tangential force), so the torques are the rolling ones:
// exactly opposite, against the relative spin, at the cap mu_r R* |Fn| (the dashpot alone
// reaches it at this spin); the forces are bitwise those without rolling resistance (a couple).
TEST(RollingBetweenGrains, TorquesAreOppositeAndCappedAtMuRTimesReffTimesFn) {
  const double mu_r = 0.2;
  const Material mat = rolling_material(mu_r);
  const double d = mat.diameter, r_eff = 0.25 * d, w = 200.0;
  const auto pair_after = [&](const Material &m, int steps) {
    Particles p;
    add_grain(p, 1, {5e-3, 3e-3, 3e-3}, {}, {0, w, 0}, m);
    add_grain(p, 2, {5e-3, 3e-3, 3e-3 + d * (1.0 - 1e-3)}, {}, {0, -w, 0}, m);
    Simulation sim(quiet_setup(m, make_box(10e-3, 6e-3, 10e-3), 1e-7), std::move(p));
    sim.run(steps);
    return sim;
  };
  const Simulation rolling = pair_after(mat, 50), plain = pair_after(Material{}, 50);
  const Particles &p = rolling.particles(), &q = plain.particles();
  const std::size_t a = rolling.index_of(1), b = rolling.index_of(2);
  ASSERT_EQ(rolling.pair_contacts(), 1);
  const double fn = std::abs(p.fz[a]);
  ASSERT_GT(fn, 0.0);
  for (const auto f : {&Particles::fx, &Particles::fy, &Particles::fz})
    EXPECT_EQ((p.*f)[a], (q.*f)[plain.index_of(1)]) << "the rolling part is a couple";
  EXPECT_EQ(q.ty[plain.index_of(1)], 0.0) << "no tangential torque without it";
  EXPECT_EQ(p.ty[a], -p.ty[b]);
  EXPECT_EQ(p.tx[a], 0.0);
  EXPECT_EQ(p.tz[a], 0.0);
  EXPECT_LT(p.ty[a], 0.0) << "against w_1 - w_2 along +y";
  EXPECT_NEAR(-p.ty[a], mu_r * r_eff * fn, 1e-12 * mu_r * r_eff * fn) << "at its cap";
  report("pair rolling torque / (mu_r R* Fn)", mu_r, -p.ty[a] / (mu_r * r_eff * fn));
  // The spring is the pair's, the same seen from either grain.
  const auto u12 = rolling.pair_rolling_history(1, 2), u21 = rolling.pair_rolling_history(2, 1);
  ASSERT_TRUE(u12 && u21);
  EXPECT_EQ(*u12, *u21);
  EXPECT_NE((*u12)[0], 0.0);
}

// The coefficients (physics.md §2.11) written out: kr* = 2.25 mu_r^2 kn*, and the dashpot
// zeta_r of the rolling mode's critical, gr* = 3 zeta_r mu_r sqrt(kn* m_r) with the rolling
// mass m_r = I_r / R*^2: for two equal grains I_r = 7/10 m r^2, R* = r / 2, m_r = 2.8 m; on a
// body I_r = 7/5 m r^2, R* = r, m_r = 1.4 m. None without mu_r.
TEST(RollingCoefficients, FollowTheNormalStiffnessAndTheRollingMass) {
  Material mat = rolling_material(0.1);
  mat.rolling_damping = 0.25;
  const TableI t = table_one(mat);
  const double m = grain_mass(mat);
  for (const auto &[c, m_r, what] : {std::tuple{t.grain_grain, 2.8 * m, "grain-grain"},
                                     std::tuple{t.grain_wall, 1.4 * m, "grain-wall"}}) {
    EXPECT_DOUBLE_EQ(c.kr_star, 2.25 * 0.01 * c.kn_star) << what;
    EXPECT_DOUBLE_EQ(c.gr_star, 3.0 * 0.25 * 0.1 * std::sqrt(c.kn_star * m_r)) << what;
    EXPECT_EQ(c.mu_r, 0.1) << what;
  }
  const TableI none = table_one(Material{});
  EXPECT_EQ(none.grain_grain.kr_star, 0.0);
  EXPECT_EQ(none.grain_grain.gr_star, 0.0);
  EXPECT_EQ(none.grain_wall.mu_r, 0.0);
}

} // namespace
} // namespace granlift
