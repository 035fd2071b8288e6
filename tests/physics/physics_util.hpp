#pragma once
// Shared set-up for the physics validation tests (tests/physics): small boxes, grains, the
// closed forms of docs/physics.md §6, a contact-event recorder and an independent RK4 of
// the normal contact ODE. Nothing here calls the engine's force code: references are computed
// from physics.md §2 / physics.md §6 formulas so that the tests can fail.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "granlift/core/box.hpp"
#include "granlift/core/material.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/core/vec3.hpp"
#include "granlift/simulation.hpp"

namespace granlift::physics {

// Notation of physics.md §6. Same material on both sides: E* = E / (2 (1 - nu^2)).
inline double effective_modulus(const Material &mat) {
  return mat.young / (2.0 * (1.0 - mat.poisson * mat.poisson));
}
inline double grain_mass(const Material &mat) {
  const double d = mat.diameter;
  return mat.density * std::numbers::pi * d * d * d / 6.0;
}

// Effective mass and radius of a contact: grain-grain m/2, d/4; grain-wall m, d/2.
struct Effective {
  double m, r;
};
inline Effective grain_grain(const Material &mat) {
  return {grain_mass(mat) / 2.0, mat.diameter / 4.0};
}
inline Effective grain_wall(const Material &mat) { return {grain_mass(mat), mat.diameter / 2.0}; }

// Coefficients of Eq. (A1) written out from physics.md §6 / physics.md §2 for one contact type,
// independently of the engine's law_coefficients(): kn* = (4/3) E* sqrt(R*) and
// gn* = -sqrt(5) beta sqrt(m* kn*) (which is physics.md's -sqrt(5/2) beta sqrt(m kn*) for
// m* = m/2 and -sqrt(5) beta sqrt(m kn*) for m* = m).
inline double ref_kn_star(const Material &mat, Effective e) {
  return 4.0 / 3.0 * effective_modulus(mat) * std::sqrt(e.r);
}
inline double ref_beta(double restitution) {
  const double l = std::log(restitution);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}
inline double ref_gn_star(const Material &mat, Effective e) {
  return -std::sqrt(5.0) * ref_beta(mat.restitution) * std::sqrt(e.m * ref_kn_star(mat, e));
}

// kt* = 3 (1 - nu)/(2 - nu) kn* and gt* = -sqrt(10/3) beta sqrt(m* kt*) (physics.md's
// -sqrt(5/3) beta sqrt(m kt*) grain-grain, -sqrt(10/3) beta sqrt(m kt*) grain-wall).
inline double ref_kt_star(const Material &mat, Effective e) {
  return 3.0 * (1.0 - mat.poisson) / (2.0 - mat.poisson) * ref_kn_star(mat, e);
}
inline double ref_gt_star(const Material &mat, Effective e) {
  return -std::sqrt(10.0 / 3.0) * ref_beta(mat.restitution) * std::sqrt(e.m * ref_kt_star(mat, e));
}

// Hertz elastic contact duration t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) (physics.md §6).
inline double hertz_contact_time(const Material &mat, Effective e, double v) {
  const double es = effective_modulus(mat);
  return 2.868 * std::pow(e.m * e.m / (e.r * es * es * v), 0.2);
}

// A measured value, written to the test's XML record (--gtest_output=xml) and to stdout, so the
// numbers behind a pass or a failure can be read off.
inline void report(const std::string &what, double parameter, double value) {
  char key[160], text[64];
  std::snprintf(key, sizeof key, "%s @ %g", what.c_str(), parameter);
  std::snprintf(text, sizeof text, "%.9g", value);
  ::testing::Test::RecordProperty(key, text);
  std::printf("[ measured ] %s = %s\n", key, text);
}

using granlift::make_box;

// A box of (lx, ly, lz), no gravity, the given material and dt, no walls.
inline SimulationSetup quiet_setup(const Material &mat, Box box, double dt) {
  SimulationSetup s;
  s.box = box;
  s.material = mat;
  s.dt = dt;
  s.gravity = {0.0, 0.0, 0.0};
  return s;
}

inline void add_grain(Particles &p, std::int64_t id, Vec3 x, Vec3 v, Vec3 w, const Material &mat) {
  const double pos[3] = {x.x, x.y, x.z}, vel[3] = {v.x, v.y, v.z}, om[3] = {w.x, w.y, w.z};
  p.push_back(id, pos, vel, om, mat.diameter, mat.density);
}

struct GrainState {
  Vec3 x, v, w;
  double radius, mass;
};
inline GrainState grain(const Simulation &sim, std::int64_t id) {
  const Particles &p = sim.particles();
  const std::size_t i = sim.index_of(id);
  return {{p.x[i], p.y[i], p.z[i]},
          {p.vx[i], p.vy[i], p.vz[i]},
          {p.wx[i], p.wy[i], p.wz[i]},
          p.radius[i],
          1.0 / p.inv_mass[i]};
}

// One contact from its first to its last step. The engine's own contact count decides when the
// contact begins and ends; the times are refined by linear interpolation of the overlap
// computed here from the positions (exact along the straight drift of a step for a head-on
// approach), so a duration is resolved far better than dt.
struct ContactEvent {
  bool began = false, ended = false;
  double t_begin = 0, t_end = 0;
  std::int64_t steps_in_contact = 0;
  std::int64_t disagreements = 0; // steps where the engine's count and overlap > 0 differ
  double duration() const { return t_end - t_begin; }
};

template <class Overlap, class InContact>
ContactEvent run_through_contact(Simulation &sim, Overlap &&overlap, InContact &&in_contact,
                                 std::int64_t max_steps) {
  ContactEvent ev;
  const double dt = sim.setup().dt;
  double prev = overlap(sim);
  for (std::int64_t s = 0; s < max_steps; ++s) {
    sim.step();
    const double d = overlap(sim);
    const bool c = in_contact(sim);
    if (c != (d > 0.0)) ++ev.disagreements;
    if (!ev.began && c) {
      ev.began = true;
      ev.t_begin = sim.time() - dt + dt * (-prev) / (d - prev);
    }
    if (ev.began && c) ++ev.steps_in_contact;
    if (ev.began && !c) {
      ev.ended = true;
      ev.t_end = sim.time() - dt + dt * prev / (prev - d);
      return ev;
    }
    prev = d;
  }
  return ev;
}

// Independent classical RK4 of the normal contact ODE of physics.md §6,
//   m* delta'' = -kn* delta^(3/2) - gn* delta^(1/4) delta',  delta(0) = 0, delta'(0) = v,
// integrated until delta returns to zero (linear interpolation of the last step). Returns the
// contact duration and the rebound speed -delta'(t_end).
struct NormalImpact {
  double duration, rebound_speed;
};
inline NormalImpact integrate_normal_impact(double m_eff, double kn_star, double gn_star, double v,
                                            double h) {
  auto accel = [&](double d, double dd) {
    if (d <= 0.0) return 0.0;
    return -(kn_star * d * std::sqrt(d) + gn_star * std::sqrt(std::sqrt(d)) * dd) / m_eff;
  };
  double t = 0.0, d = 0.0, dd = v;
  for (std::int64_t k = 0; k < std::int64_t(1) << 40; ++k) {
    const double a1 = accel(d, dd);
    const double d2 = d + 0.5 * h * dd, v2 = dd + 0.5 * h * a1;
    const double a2 = accel(d2, v2);
    const double d3 = d + 0.5 * h * v2, v3 = dd + 0.5 * h * a2;
    const double a3 = accel(d3, v3);
    const double d4 = d + h * v3, v4 = dd + h * a3;
    const double a4 = accel(d4, v4);
    const double dn = d + h / 6.0 * (dd + 2.0 * v2 + 2.0 * v3 + v4);
    const double vn = dd + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    if (k > 0 && dn <= 0.0) {
      const double f = d / (d - dn);
      return {t + f * h, -(dd + f * (vn - dd))};
    }
    t += h;
    d = dn;
    dd = vn;
  }
  return {0.0, 0.0};
}

} // namespace granlift::physics
