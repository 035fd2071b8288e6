#pragma once
// Hertz-Mindlin contact with tangential history: paper Eq. (A1), Table I, physics.md §2.
//
// Conventions (ARCHITECTURE.md): `n` is the unit normal pointing from body j into body i; `v*`
// is the velocity of i relative to j at the contact point; the history `s` is the tangential
// displacement of i relative to j accumulated since the contact began; the returned force acts
// on i (j receives its opposite). The function is pure apart from the history it is handed.
#include <cmath>

#include "granlift/core/material.hpp"

namespace granlift {

// Where the law stops describing a contact: an overlap of half the smaller diameter. There the
// smaller grain's centre has reached its partner's surface (a grain's centre has reached a
// body's surface): the grains are passing through each other, which no contact law describes.
// Healthy dense packings stay far below it: a 100 rho_g lid over h~/D = 31 with the cylinder
// dragged through at I = 0.016 peaks at 0.10 d in front of the cylinder, 0.035 d at the
// 99.9th percentile (docs/physics.md §2.9). The blow-up check ([checks] max_overlap_d) and the
// input check of a particle file stop there by default.
inline constexpr double kOverlapLimit = 0.5;

// The approach speed at which a head-on impact under the law's elastic part (the damping only
// lowers the peak) reaches the overlap `delta`: 1/2 m* v^2 = 2/5 kn* delta^(5/2). A grain
// faster than this for delta = kOverlapLimit d has gained energy that no contact can hold:
// for the default grain 21 m/s, ten times the free fall through a paper-size box.
inline double impact_speed_for_overlap(const ContactCoefficients &c, double m_eff, double delta) {
  return std::sqrt(0.8 * c.kn_star * delta * delta * std::sqrt(delta) / m_eff);
}

struct ContactOutput {
  double fx, fy, fz;  // total force on i [N]
  double tx, ty, tz;  // tangential part of it [N] (torque on i is -r_i n x Ft)
};

// One contact of overlap `delta` > 0. Normal: Fn = kn* sqrt(d) d + gn* d^(1/4) v_approach with
// v_approach = -v.n, not clamped at zero (only then is the restitution exactly e, physics.md §2).
// Tangential: the history is rotated into the current tangential plane keeping its length,
// advanced by vt dt, and Ft = -(kt* sqrt(d) s + gt* d^(1/4) vt); when |Ft| > mu |Fn| the force
// is scaled back onto the Coulomb cone and the spring alone is set to carry it (s = -Ft/kt).
[[gnu::always_inline]] inline ContactOutput
hertz_mindlin(const ContactCoefficients &c, double delta, double nx, double ny, double nz,
              double vx, double vy, double vz, double &sx, double &sy, double &sz, double dt) {
  const double sqrt_d = std::sqrt(delta);
  const double quart_d = std::sqrt(sqrt_d);
  const double kn = c.kn_star * sqrt_d, kt = c.kt_star * sqrt_d;
  const double gn = c.gn_star * quart_d, gt = c.gt_star * quart_d;

  const double vn = vx * nx + vy * ny + vz * nz;
  const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
  const double fn = kn * delta - gn * vn;

  // Rotate the stored spring into the tangential plane as the pair turns, keeping |s|.
  const double s_dot_n = sx * nx + sy * ny + sz * nz;
  const double s2_old = sx * sx + sy * sy + sz * sz;
  double px = sx - s_dot_n * nx, py = sy - s_dot_n * ny, pz = sz - s_dot_n * nz;
  const double s2_new = px * px + py * py + pz * pz;
  const double keep = s2_new > 0.0 ? std::sqrt(s2_old / s2_new) : 1.0;
  px = px * keep + vtx * dt;
  py = py * keep + vty * dt;
  pz = pz * keep + vtz * dt;

  double ftx = -(kt * px + gt * vtx);
  double fty = -(kt * py + gt * vty);
  double ftz = -(kt * pz + gt * vtz);
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const double fmax = c.mu * std::fabs(fn);
  if (ft2 > fmax * fmax) {
    const double scale = fmax / std::sqrt(ft2);
    ftx *= scale;
    fty *= scale;
    ftz *= scale;
    const double inv_kt = 1.0 / kt;
    px = -ftx * inv_kt;
    py = -fty * inv_kt;
    pz = -ftz * inv_kt;
  }
  sx = px;
  sy = py;
  sz = pz;
  return {fn * nx + ftx, fn * ny + fty, fn * nz + ftz, ftx, fty, ftz};
}

} // namespace granlift
