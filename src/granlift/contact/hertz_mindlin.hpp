#pragma once
// Hertz-Mindlin contact with tangential history: paper Eq. (A1), Table I, physics.md §2.
//
// Conventions (ARCHITECTURE.md): `n` is the unit normal pointing from body j into body i; `v`
// is the velocity of i relative to j at the contact point; the history `s` is the tangential
// displacement of i relative to j accumulated since the contact began; the returned force acts
// on i (j receives its opposite). The law is pure apart from the history it is handed.
//
// The law is written once, in parts, over a number type T (contact/lanes.hpp): `double` for one
// contact, an xsimd batch for eight contacts of the AVX-512 pair pass, which thus gives the
// same bits. `Coef` holds kn_star, kt_star, gn_star, gt_star and mu as T or double: a
// ContactCoefficients, or one value per lane. The parts, in the order hertz_mindlin composes
// them: contact_frame (what they share), normal_force, tangential_force and, where asked,
// rolling_resistance (both a capped_spring: rotate_spring, coulomb_cap). A branch is a select over the
// lanes; each operation is one IEEE operation per lane, in the order written here.
#include <cmath>

#include "granlift/contact/lanes.hpp"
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
// For the linear law (1/2 m* v^2 = 1/2 kn delta^2): v = delta sqrt(kn / m*).
inline double impact_speed_for_overlap(const ContactCoefficients &c, double m_eff, double delta,
                                       ContactLaw law = ContactLaw::hertz_mindlin) {
  if (law == ContactLaw::linear) return delta * std::sqrt(c.kn_star / m_eff);
  return std::sqrt(0.8 * c.kn_star * delta * delta * std::sqrt(delta) / m_eff);
}

template <class T> struct ContactForce {
  Lane3<T> f;  // total force on i [N]
  Lane3<T> ft; // tangential part of it [N] (torque on i is -r_i n x Ft)
};

// What the parts share: the overlap `delta` > 0 and the law's scales of the stiffness and the
// damping (Hertz-Mindlin: delta^(1/2) and delta^(1/4); the linear law: 1 and 1), the normal,
// and the relative velocity split into vn = v.n and vt = v - vn n.
template <class T> struct ContactFrame {
  T delta, sqrt_d, quart_d; // delta, the stiffness scale, the damping scale
  Lane3<T> n;
  T vn;
  Lane3<T> vt;
};

template <class T>
[[gnu::always_inline]] inline ContactFrame<T> contact_frame(const T &delta, const Lane3<T> &n,
                                                            const Lane3<T> &v, bool linear) {
  const T sqrt_d = linear ? T(1.0) : lanes::sqrt(delta);
  const T vn = dot(v, n);
  return {delta, sqrt_d, linear ? T(1.0) : lanes::sqrt(sqrt_d), n, vn,
          {v.x - vn * n.x, v.y - vn * n.y, v.z - vn * n.z}};
}

// Normal part, Hertz spring and dashpot: Fn = kn* sqrt(d) d - gn* d^(1/4) vn, with the approach
// speed -vn not clamped at zero (only then is the restitution exactly e, physics.md §2).
template <class T, class Coef>
[[gnu::always_inline]] inline T normal_force(const Coef &c, const ContactFrame<T> &k) {
  return c.kn_star * k.sqrt_d * k.delta - c.gn_star * k.quart_d * k.vn;
}

// The stored spring rotated into the current tangential plane as the pair turns, keeping |s|
// (left as it is where it lies along n).
template <class T>
[[gnu::always_inline]] inline Lane3<T> rotate_spring(const Lane3<T> &s, const Lane3<T> &n) {
  const T s_dot_n = dot(s, n);
  const T s2_old = dot(s, s);
  const Lane3<T> p = {s.x - s_dot_n * n.x, s.y - s_dot_n * n.y, s.z - s_dot_n * n.z};
  const T s2_new = dot(p, p);
  const T keep = lanes::select(s2_new > T(0.0), lanes::sqrt(s2_old / s2_new), T(1.0));
  return {p.x * keep, p.y * keep, p.z * keep};
}

// Coulomb cap: where |Ft| > mu |Fn| the force is scaled back onto the cone and the spring `s`
// alone is set to carry it (s = -Ft / kt).
template <class T>
[[gnu::always_inline]] inline void coulomb_cap(const T &mu, const T &fn, const T &kt,
                                               Lane3<T> &ft, Lane3<T> &s) {
  const T ft2 = dot(ft, ft);
  const T fmax = mu * lanes::abs(fn);
  const auto slide = ft2 > fmax * fmax;
  if (!lanes::any(slide))
    return;
  const T scale = fmax / lanes::sqrt(ft2);
  ft = select3(slide, Lane3<T>{ft.x * scale, ft.y * scale, ft.z * scale}, ft);
  const T inv_kt = T(1.0) / kt;
  s = select3(slide,
              Lane3<T>{lanes::neg(ft.x) * inv_kt, lanes::neg(ft.y) * inv_kt,
                       lanes::neg(ft.z) * inv_kt},
              s);
}

// A spring with history and a dashpot, capped: the history `s` is rotated into the current
// tangential plane, advanced by u dt, F = -(k* sqrt(d) s + g* d^(1/4) u), capped at mu |fn|.
// Returns F, leaves the new history in `s`. The tangential part and the rolling part.
template <class T, class K>
[[gnu::always_inline]] inline Lane3<T> capped_spring(const K &k_star, const K &g_star, const K &mu,
                                                     const ContactFrame<T> &k, const T &fn,
                                                     const Lane3<T> &u, Lane3<T> &s, const T &dt) {
  const T kt = k_star * k.sqrt_d, gt = g_star * k.quart_d;
  const Lane3<T> r = rotate_spring(s, k.n);
  s = {r.x + u.x * dt, r.y + u.y * dt, r.z + u.z * dt};
  Lane3<T> f = {lanes::neg(kt * s.x + gt * u.x), lanes::neg(kt * s.y + gt * u.y),
                lanes::neg(kt * s.z + gt * u.z)};
  coulomb_cap(T(mu), fn, kt, f, s);
  return f;
}

// Tangential part, Mindlin spring with history and dashpot: capped_spring on the sliding
// velocity vt with kt*, gt*, mu. Returns Ft, leaves the new history in `s`.
template <class T, class Coef>
[[gnu::always_inline]] inline Lane3<T> tangential_force(const Coef &c, const ContactFrame<T> &k,
                                                        const T &fn, Lane3<T> &s, const T &dt) {
  return capped_spring(c.kt_star, c.gt_star, c.mu, k, fn, k.vt, s, dt);
}

// The rolling part (physics.md §2.11; the elastic-plastic spring-dashpot "EPSD" family, as
// LAMMPS `rolling sds`): what the caller gives and what it gets back. `vr` is the rolling
// velocity R* (w_i - w_j) x n (the same seen from j: both factors change sign), `u` its spring
// (no sign change from j either), `fr` the resistance: the torque on i is R* n x Fr, on j its
// opposite (a couple: no force).
template <class T> struct Rolling {
  Lane3<T> vr;
  Lane3<T> u;
  Lane3<T> fr;
};

// Rolling part: capped_spring on vr with kr*, gr*, mu_r: Fr = -(kr u + gr vr), |Fr| <= mu_r |Fn|,
// so the torque is at most mu_r R* |Fn|.
template <class T, class Coef>
[[gnu::always_inline]] inline void rolling_resistance(const Coef &c, const ContactFrame<T> &k,
                                                      const T &fn, Rolling<T> &roll, const T &dt) {
  roll.fr = capped_spring(c.kr_star, c.gr_star, c.mu_r, k, fn, roll.vr, roll.u, dt);
}

// Coefficients with a rolling part (a ContactCoefficients, the AVX-512 pass's RollingLaw8; its
// Law8, for the pass without rolling resistance, has none).
template <class Coef>
concept WithRolling = requires(const Coef &c) { c.mu_r; };

// One contact of overlap `delta` > 0: the parts composed (`linear`: the linear spring-dashpot
// law, whose coefficients c then hold kn, kt, gamma_n, gamma_t: core/material.hpp), and where
// `roll` is given the rolling resistance (the paper's model has none: Eq. A1).
template <class T, class Coef>
[[gnu::always_inline]] inline ContactForce<T>
hertz_mindlin(const Coef &c, const T &delta, const Lane3<T> &n, const Lane3<T> &v, Lane3<T> &s,
              const T &dt, bool linear = false, Rolling<T> *roll = nullptr) {
  const ContactFrame<T> k = contact_frame(delta, n, v, linear);
  const T fn = normal_force(c, k);
  const Lane3<T> ft = tangential_force(c, k, fn, s, dt);
  if constexpr (WithRolling<Coef>)
    if (roll)
      rolling_resistance(c, k, fn, *roll, dt);
  return {{fn * n.x + ft.x, fn * n.y + ft.y, fn * n.z + ft.z}, ft};
}

} // namespace granlift
