// Oblique impact of a sphere on a plane (physics.md §6 rows "oblique impact, gross sliding" and
// "oblique impact, sticking"), no gravity, no initial spin.
#include <cmath>
#include <cstdint>
#include <numbers>

#include <gtest/gtest.h>

#include "granlift/simulation.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

// Velocities after the impact: tangential (x) and normal (z) centre velocity, spin about y.
struct Rebound {
  double vx, vz, wy;
  double jn = 0, jn_abs = 0;  // normal impulse of the wall on the grain, signed and of |Fn|
};

constexpr double kWallHeight = 1e-3;

// Impact at speed V, `angle` from the normal, in the xz-plane onto a bottom PlaneWall, starting
// 3 vn dt_100 above it with dt_100 = t_c(vn)/100 (the default step). Velocities are read 5
// steps after the engine reports the contact over.
struct ObliqueCase {
  double angle_deg, speed;
  double vn() const { return speed * std::cos(angle_deg * std::numbers::pi / 180); }
  double vt() const { return speed * std::sin(angle_deg * std::numbers::pi / 180); }
  double dt(const Material &mat) const {
    return hertz_contact_time(mat, grain_wall(mat), vn()) / 100.0;
  }
};

Rebound engine_impact(const Material &mat, const ObliqueCase &c, double dt) {
  const double r = 0.5 * mat.diameter;
  SimulationSetup setup = quiet_setup(mat, make_box(6e-3, 6e-3, 6e-3), dt);
  setup.walls.push_back(PlaneWall{kWallHeight, true});
  Particles p;
  add_grain(p, 1, {3e-3, 3e-3, kWallHeight + r + 3.0 * c.vn() * c.dt(mat)}, {c.vt(), 0, -c.vn()},
            {}, mat);
  Simulation sim(setup, std::move(p));
  double jn = 0.0, jn_abs = 0.0;
  const ContactEvent ev = run_through_contact(
      sim, [r](const Simulation &s) { return r - (grain(s, 1).x.z - kWallHeight); },
      [&](const Simulation &s) {
        // The force of step k acts for dt in total (two half kicks around it).
        jn -= s.wall_force(0)[2] * dt;
        jn_abs += std::fabs(s.wall_force(0)[2]) * dt;
        return s.wall_contacts(0) > 0;
      },
      1000000);
  EXPECT_TRUE(ev.began && ev.ended);
  EXPECT_EQ(ev.disagreements, 0);
  sim.run(5);
  const GrainState g = grain(sim, 1);
  EXPECT_EQ(g.w.x, 0.0);
  EXPECT_EQ(g.w.z, 0.0);
  EXPECT_EQ(g.v.y, 0.0);
  return {g.v.x, g.v.z, g.w.y, jn, jn_abs};
}

// An independent integration of the same law (physics.md §2, Eq. A1) for one sphere on the plane
// z = h, written from physics.md §2 and not from the engine: state (z, vx, vz, wy, s), normal +z,
// slip at the contact point u = vx - r wy, Fn = kn* sqrt(d) d - gn* d^(1/4) vz (vz < 0 while
// approaching), trial spring s + u dt, Ft = -(kt* sqrt(d) s + gt* d^(1/4) u), capped at
// mu |Fn| with the spring reset to -Ft / kt, torque about y = -r Ft, I = (2/5) m r^2. Velocity
// Verlet with the damping and slip evaluated at the half-step velocities (physics.md §2, dt given).
Rebound reference_impact(const Material &mat, const ObliqueCase &c, double dt) {
  const Effective e = grain_wall(mat);
  const double kn = ref_kn_star(mat, e), kt = ref_kt_star(mat, e);
  const double gn = ref_gn_star(mat, e), gt = ref_gt_star(mat, e), mu = mat.friction;
  const double r = 0.5 * mat.diameter, m = grain_mass(mat), inertia = 0.4 * m * r * r;
  double z = r + 3.0 * c.vn() * c.dt(mat), vx = c.vt(), vz = -c.vn(), wy = 0.0, s = 0.0;
  double fx = 0.0, fz = 0.0, ty = 0.0;
  bool touched = false;
  for (std::int64_t k = 0; k < 100000000; ++k) {
    vx += 0.5 * dt * fx / m;
    vz += 0.5 * dt * fz / m;
    wy += 0.5 * dt * ty / inertia;
    z += dt * vz;
    const double delta = r - z;
    if (delta > 0.0) {
      touched = true;
      const double sq = std::sqrt(delta), qu = std::sqrt(sq);
      const double fn = kn * sq * delta - gn * qu * vz;
      const double u = vx - r * wy;
      s += u * dt;
      double ft = -(kt * sq * s + gt * qu * u);
      if (std::fabs(ft) > mu * std::fabs(fn)) {
        ft = std::copysign(mu * std::fabs(fn), ft);
        s = -ft / (kt * sq);
      }
      fx = ft;
      fz = fn;
      ty = -r * ft;
    } else {
      s = fx = fz = ty = 0.0;
    }
    vx += 0.5 * dt * fx / m;
    vz += 0.5 * dt * fz / m;
    wy += 0.5 * dt * ty / inertia;
    if (touched && delta <= 0.0) break;
  }
  return {vx, vz, wy};
}

class GrossSliding : public ::testing::TestWithParam<double> {};

// physics.md §6 "oblique impact, gross sliding": when the contact point slides throughout
// (vt/vn > (7/2) mu (1+e) = 2.8, beyond about 70.3 deg from the normal) the tangential impulse
// is mu times the normal impulse (Coulomb), so the tangential speed drops by mu Jn / m and the
// spin becomes (5/2) mu Jn / (m r); 1 %.
//
// The row's closed form writes Jn = (1+e) m vn, which assumes Fn >= 0 throughout. physics.md §2 does
// not clamp Fn (that is what makes the restitution exactly e): near separation the damping makes
// Fn slightly attractive, and the Coulomb limit mu |Fn| keeps resisting the slip there. The
// Coulomb impulse is then mu times the integral of |Fn|, which exceeds (1+e) m vn by the
// attractive tail (about 4 % for e = 0.6: the engine and the independent integration below
// agree on it). So the test checks the impulse ratio against the measured integral of |Fn|,
// checks the net normal impulse against (1+e) m vn, and checks that the departure from the
// row's closed form is exactly that of the attractive tail.
TEST_P(GrossSliding, TangentialImpulseIsMuTimesNormalImpulse) {
  const Material mat;
  const ObliqueCase c{GetParam(), 1.0};
  ASSERT_GT(c.vt() / c.vn(), 3.5 * mat.friction * (1.0 + mat.restitution));
  const double r = 0.5 * mat.diameter, mu = mat.friction, e = mat.restitution;
  const double m = grain_mass(mat);
  const Rebound out = engine_impact(mat, c, c.dt(mat));

  const double dvt_expected = mu * out.jn_abs / m;
  const double w_expected = 2.5 * mu * out.jn_abs / (m * r);
  const double dvt = c.vt() - out.vx;
  EXPECT_NEAR(out.vz / c.vn(), e, 0.005 * e);
  EXPECT_NEAR(out.jn, (1.0 + e) * m * c.vn(), 0.005 * (1.0 + e) * m * c.vn());
  EXPECT_NEAR(dvt, dvt_expected, 0.01 * dvt_expected) << c.angle_deg << " deg";
  EXPECT_NEAR(out.wy, w_expected, 0.01 * w_expected) << c.angle_deg << " deg";
  // Departure from mu (1+e) vn: the attractive tail, Jn_abs / Jn, and nothing else.
  const double closed_form = mu * (1.0 + e) * c.vn();
  EXPECT_NEAR(dvt / closed_form, out.jn_abs / out.jn, 0.01 * out.jn_abs / out.jn);
  // Still sliding at the end: the contact point moves forward.
  EXPECT_GT(out.vx - r * out.wy, 0.0);
  report("gross sliding dvt / (mu Jn_abs / m)", c.angle_deg, dvt / dvt_expected);
  report("gross sliding w / ((5/2) mu Jn_abs / (m r))", c.angle_deg, out.wy / w_expected);
  report("gross sliding dvt / (mu (1+e) vn)", c.angle_deg, dvt / closed_form);
  report("attractive tail Jn_abs / Jn", c.angle_deg, out.jn_abs / out.jn);
  report("gross sliding vz / vn", c.angle_deg, out.vz / c.vn());
}

INSTANTIATE_TEST_SUITE_P(Angles, GrossSliding, ::testing::Values(80.0, 85.0),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return std::to_string(int(info.param)) + "deg";
                         });

class Sticking : public ::testing::TestWithParam<double> {};

// physics.md §6 "oblique impact, sticking": below 70.3 deg the Mindlin spring and damping set
// the rebound; the rebound tangential velocity and spin are compared, within 1 %, with the
// independent integration above:
//  - at the same dt (t_c/100): the engine carries out the law of physics.md §2 step for step;
//  - converged: the engine at t_c/1000 against the reference at t_c/20000. The discrete law
//    converges only at first order in dt near the stick/slip threshold (at 30 deg the damping
//    alone nearly reaches the Coulomb cap at first touch): at t_c/100 the 30 deg rebound is
//    1.4 % (vx) and 3.4 % (spin) away from its converged value, so that check runs at t_c/1000.
TEST_P(Sticking, ReboundMatchesIndependentIntegration) {
  const Material mat;
  const ObliqueCase c{GetParam(), 1.0};
  ASSERT_LT(c.vt() / c.vn(), 3.5 * mat.friction * (1.0 + mat.restitution));
  const double r = 0.5 * mat.diameter;
  const double dt = c.dt(mat);
  const Rebound out = engine_impact(mat, c, dt);
  const Rebound same_dt = reference_impact(mat, c, dt);
  EXPECT_NEAR(out.vx, same_dt.vx, 0.01 * std::fabs(same_dt.vx)) << c.angle_deg << " deg, same dt";
  EXPECT_NEAR(out.wy, same_dt.wy, 0.01 * std::fabs(same_dt.wy)) << c.angle_deg << " deg, same dt";

  const Rebound out_fine = engine_impact(mat, c, dt / 10.0);
  const Rebound converged = reference_impact(mat, c, dt / 200.0);
  EXPECT_NEAR(out_fine.vx, converged.vx, 0.01 * std::fabs(converged.vx))
      << c.angle_deg << " deg, converged";
  EXPECT_NEAR(out_fine.wy, converged.wy, 0.01 * std::fabs(converged.wy))
      << c.angle_deg << " deg, converged";
  // Not the gross-sliding regime: the tangential impulse stays below the Coulomb value
  // mu (1+e) vn.
  EXPECT_LT(c.vt() - out.vx, mat.friction * (1.0 + mat.restitution) * c.vn());
  report("sticking vx / vx_ref, same dt", c.angle_deg, out.vx / same_dt.vx);
  report("sticking wy / wy_ref, same dt", c.angle_deg, out.wy / same_dt.wy);
  report("sticking vx(t_c/1000) / vx_ref(t_c/20000)", c.angle_deg, out_fine.vx / converged.vx);
  report("sticking wy(t_c/1000) / wy_ref(t_c/20000)", c.angle_deg, out_fine.wy / converged.wy);
  report("sticking vx(t_c/100) / vx_ref(t_c/20000)", c.angle_deg, out.vx / converged.vx);
  report("sticking wy(t_c/100) / wy_ref(t_c/20000)", c.angle_deg, out.wy / converged.wy);
  report("sticking final slip (vx - r wy) / vt", c.angle_deg, (out.vx - r * out.wy) / c.vt());
}

INSTANTIATE_TEST_SUITE_P(Angles, Sticking, ::testing::Values(30.0, 50.0),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return std::to_string(int(info.param)) + "deg";
                         });

// The gross-sliding engine result is also that of the independent integration of the law
// (1 %), which separates "the engine does not implement physics.md §2" from "the closed form of
// physics.md §6 does not hold for physics.md §2" when the closed-form test above fails.
TEST(GrossSlidingLaw, EngineMatchesIndependentIntegration) {
  const Material mat;
  for (double angle : {80.0, 85.0}) {
    const ObliqueCase c{angle, 1.0};
    const Rebound out = engine_impact(mat, c, c.dt(mat));
    const Rebound ref = reference_impact(mat, c, c.dt(mat) / 200.0);
    const double dvt = c.vt() - out.vx, dvt_ref = c.vt() - ref.vx;
    EXPECT_NEAR(dvt, dvt_ref, 0.01 * dvt_ref) << angle << " deg";
    EXPECT_NEAR(out.wy, ref.wy, 0.01 * ref.wy) << angle << " deg";
    report("gross sliding dvt / dvt_ref(t_c/20000)", angle, dvt / dvt_ref);
    report("gross sliding dvt_ref(t_c/20000) / (mu (1+e) vn)", angle,
           dvt_ref / (mat.friction * (1.0 + mat.restitution) * c.vn()));
  }
}

} // namespace
} // namespace granlift
