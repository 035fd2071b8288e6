// Hertz normal contact (physics.md §6 rows "static Hertz", "elastic contact duration",
// "damped duration"): the pure law at rest, and the duration of a head-on grain-grain and
// grain-wall impact run through the whole engine.
#include <cmath>
#include <cstdint>
#include <utility>

#include <gtest/gtest.h>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/core/material.hpp"
#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

// physics.md §6 "static Hertz": Fn = kn* delta^(3/2), exact up to round-off (relative 1e-12),
// for both columns of Table I and overlaps over four decades, along an oblique normal. The law
// is called directly with zero relative velocity and zero history: no tangential force, the
// history stays zero.
TEST(HertzStatic, NormalForceIsKnStarDeltaToTheThreeHalves) {
  const Material mat;
  const TableI t = table_one(mat);
  const Vec3 n = (1.0 / std::sqrt(14.0)) * Vec3{1.0, -2.0, 3.0};
  const std::pair<Effective, ContactCoefficients> columns[] = {{grain_grain(mat), t.grain_grain},
                                                               {grain_wall(mat), t.grain_wall}};
  for (const auto &[e, c] : columns) {
    const double kn_star = ref_kn_star(mat, e);
    for (double delta : {1e-8, 1e-7, 1e-6, 1e-5, 1e-4}) {
      Lane3<double> s = {0, 0, 0};
      const ContactForce<double> f = hertz_mindlin(c, delta, {n.x, n.y, n.z}, {0, 0, 0}, s, 1e-6);
      const double fn = kn_star * std::pow(delta, 1.5);
      EXPECT_NEAR(f.f.x, fn * n.x, 1e-12 * fn) << "delta " << delta;
      EXPECT_NEAR(f.f.y, fn * n.y, 1e-12 * fn) << "delta " << delta;
      EXPECT_NEAR(f.f.z, fn * n.z, 1e-12 * fn) << "delta " << delta;
      EXPECT_EQ(f.ft.x, 0.0);
      EXPECT_EQ(f.ft.y, 0.0);
      EXPECT_EQ(f.ft.z, 0.0);
      EXPECT_EQ(s.x, 0.0);
      EXPECT_EQ(s.y, 0.0);
      EXPECT_EQ(s.z, 0.0);
    }
  }
}

// Head-on collision along x of grain 1 (speed v) onto grain 2 at rest, no gravity; returns the
// contact event. dt is set by the caller.
ContactEvent grain_grain_impact(const Material &mat, double v, double dt) {
  const double d = mat.diameter;
  Particles p;
  const double gap = 3.0 * v * dt;
  add_grain(p, 1, {4e-3, 3e-3, 3e-3}, {v, 0, 0}, {}, mat);
  add_grain(p, 2, {4e-3 + d + gap, 3e-3, 3e-3}, {}, {}, mat);
  Simulation sim(quiet_setup(mat, make_box(12e-3, 6e-3, 6e-3), dt), std::move(p));
  auto overlap = [d](const Simulation &s) {
    return d - std::fabs(s.setup().box.min_image(0, grain(s, 2).x.x - grain(s, 1).x.x));
  };
  auto in_contact = [](const Simulation &s) { return s.pair_contacts() > 0; };
  return run_through_contact(sim, overlap, in_contact, 100000);
}

// Head-on impact of a grain onto a bottom PlaneWall at speed v.
ContactEvent grain_wall_impact(const Material &mat, double v, double dt) {
  const double r = 0.5 * mat.diameter;
  Particles p;
  add_grain(p, 1, {3e-3, 3e-3, r + 3.0 * v * dt}, {0, 0, -v}, {}, mat);
  SimulationSetup setup = quiet_setup(mat, make_box(6e-3, 6e-3, 6e-3), dt);
  setup.walls.push_back(PlaneWall{0.0, true});
  Simulation sim(setup, std::move(p));
  auto overlap = [r](const Simulation &s) { return r - grain(s, 1).x.z; };
  auto in_contact = [](const Simulation &s) { return s.wall_contacts(0) > 0; };
  return run_through_contact(sim, overlap, in_contact, 100000);
}

// physics.md §6 "elastic contact duration": with e = 1 (beta = 0) a head-on grain-grain impact
// lasts t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5), 3.03e-4 s at 0.1 m/s; within 2 % with
// dt <= t_c/100. Second speed 1 m/s (t_c = 1.91e-4 s).
TEST(HertzDuration, ElasticGrainGrainMatchesHertzTime) {
  Material mat;
  mat.restitution = 1.0;
  EXPECT_NEAR(hertz_contact_time(mat, grain_grain(mat), 0.1), 3.03e-4, 0.005e-4);
  for (double v : {0.1, 1.0}) {
    const double tc = hertz_contact_time(mat, grain_grain(mat), v);
    const ContactEvent ev = grain_grain_impact(mat, v, tc / 100.0);
    ASSERT_TRUE(ev.began && ev.ended) << "v " << v;
    EXPECT_EQ(ev.disagreements, 0);
    EXPECT_NEAR(ev.duration(), tc, 0.02 * tc) << "v " << v << " m/s";
    report("elastic grain-grain t/t_c", v, ev.duration() / tc);
  }
}

// Same closed form for the sphere-plane contact (m* = m, R* = d/2) at 0.1 m/s; 2 %,
// dt = t_c/100.
TEST(HertzDuration, ElasticGrainWallMatchesHertzTime) {
  Material mat;
  mat.restitution = 1.0;
  const double v = 0.1;
  const double tc = hertz_contact_time(mat, grain_wall(mat), v);
  const ContactEvent ev = grain_wall_impact(mat, v, tc / 100.0);
  ASSERT_TRUE(ev.began && ev.ended);
  EXPECT_EQ(ev.disagreements, 0);
  EXPECT_NEAR(ev.duration(), tc, 0.02 * tc);
  report("elastic grain-wall t/t_c", v, ev.duration() / tc);
}

// physics.md §6 "damped duration": with e = 0.6 the contact lasts longer than t_c; compare with
// an independent RK4 (step t_c/1e5) of m* delta'' = -kn* delta^(3/2) - gn* delta^(1/4) delta'
// with the coefficients of physics.md §2 written out in physics_util.hpp; within 1 %, dt = t_c/100.
// Grain-grain at 0.1 m/s and grain-wall at 1 m/s.
TEST(HertzDuration, DampedMatchesIntegratedOde) {
  const Material mat;
  struct Case {
    Effective e;
    double v;
    bool wall;
  };
  for (const Case c : {Case{grain_grain(mat), 0.1, false}, Case{grain_wall(mat), 1.0, true}}) {
    const double tc = hertz_contact_time(mat, c.e, c.v);
    const NormalImpact ref = integrate_normal_impact(c.e.m, ref_kn_star(mat, c.e),
                                                     ref_gn_star(mat, c.e), c.v, tc * 1e-5);
    // The reference itself: longer than the elastic time, rebound at e (a check on the RK4).
    EXPECT_GT(ref.duration, 1.03 * tc);
    EXPECT_NEAR(ref.rebound_speed / c.v, mat.restitution, 1e-5);
    const ContactEvent ev =
        c.wall ? grain_wall_impact(mat, c.v, tc / 100.0) : grain_grain_impact(mat, c.v, tc / 100.0);
    ASSERT_TRUE(ev.began && ev.ended);
    EXPECT_EQ(ev.disagreements, 0);
    EXPECT_NEAR(ev.duration(), ref.duration, 0.01 * ref.duration)
        << (c.wall ? "grain-wall" : "grain-grain") << " at " << c.v << " m/s";
    report(c.wall ? "damped grain-wall t/t_ode" : "damped grain-grain t/t_ode", c.v,
           ev.duration() / ref.duration);
  }
}

} // namespace
} // namespace granlift
