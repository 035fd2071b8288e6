#pragma once
// The force stages of a step: per-pair contact forces into the pair list, then a per-particle
// reduction in a fixed order (own pairs, then reverse pairs, then the rigid bodies, then
// gravity). Every particle's force is a function of the state only, never of the thread
// count or schedule; rigid-body totals are summed over fixed blocks in block order.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/forces/coefficients.hpp"
#include "granlift/core/box.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/geometry/obstacles.hpp"
#include "granlift/neighbor/pair_list.hpp"

namespace granlift {

// Per grain and rigid body: the tangential spring, and the force the body exerted on the grain
// this step (zero out of contact, for the measurements). Permuted with the particles.
struct BodyHistory {
  std::vector<double> sx, sy, sz;
  std::vector<double> fx, fy, fz;
  auto arrays() { return std::array{&sx, &sy, &sz, &fx, &fy, &fz}; }
  void resize(std::size_t n) {
    for (auto *a : arrays()) a->resize(n, 0.0);
  }
};

// The rigid bodies of a step: plane walls first, then the optional cylinder.
struct Bodies {
  std::vector<PlaneWall> walls;
  bool has_cylinder = false;
  Cylinder cylinder;
  std::size_t count() const { return walls.size() + (has_cylinder ? 1 : 0); }
};

inline constexpr std::size_t kMaxBodies = 4;
inline constexpr std::size_t kReductionBlock = 512;

struct BodyForces {
  std::array<std::array<double, 3>, kMaxBodies> force{};  // force of the grains on each body
  std::int64_t contacts[kMaxBodies] = {};
};

// Force on i from pairs [q0, q1) of the list; returns the number of them in contact. One flat
// loop over pairs (not nested over i) so that it vectorises: no branch, the non-touching pairs
// are masked out by selects. The callers (pair_forces) split the list over threads.
template <class Coef>
[[gnu::always_inline]] inline std::int64_t compute_pair_forces(const Particles &p, PairList &list,
                                                               const Coef &coef, double dt,
                                                               std::size_t q0, std::size_t q1) {
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const double *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  const double *wx = p.wx.data(), *wy = p.wy.data(), *wz = p.wz.data();
  const double *rad = p.radius.data();
  const std::uint32_t *il = list.i.data(), *jl = list.j.data();
  const std::uint8_t *img = list.image.data();
  double *hx = list.hx.data(), *hy = list.hy.data(), *hz = list.hz.data();
  double *fx = list.fx.data(), *fy = list.fy.data(), *fz = list.fz.data();
  double *cx = list.cx.data(), *cy = list.cy.data(), *cz = list.cz.data();
  const double *shx = list.shift_x, *shy = list.shift_y;
  std::int64_t contacts = 0;
#pragma omp simd reduction(+ : contacts)
  for (std::size_t q = q0; q < q1; ++q) {
    const std::uint32_t i = il[q], j = jl[q];
    const double ri = rad[i], rj = rad[j];
    const double dx = x[i] - x[j] + shx[img[q]], dy = y[i] - y[j] + shy[img[q]], dz = z[i] - z[j];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double rsum = ri + rj;
    const bool touch = r2 < rsum * rsum;
    contacts += touch ? 1 : 0;
    const double r = std::sqrt(r2), inv_r = 1.0 / r;
    const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
    // Relative velocity of i to j at the contact point: v_i - v_j - (r_i w_i + r_j w_j) x n.
    const double ox = ri * wx[i] + rj * wx[j], oy = ri * wy[i] + rj * wy[j],
                 oz = ri * wz[i] + rj * wz[j];
    const double vrx = vx[i] - vx[j] - (oy * nz - oz * ny);
    const double vry = vy[i] - vy[j] - (oz * nx - ox * nz);
    const double vrz = vz[i] - vz[j] - (ox * ny - oy * nx);
    double sx = hx[q], sy = hy[q], sz = hz[q];
    const ContactOutput f = hertz_mindlin(coef.pair(i, j), touch ? rsum - r : 0.0, nx, ny, nz,
                                          vrx, vry, vrz, sx, sy, sz, dt);
    hx[q] = touch ? sx : 0.0;
    hy[q] = touch ? sy : 0.0;
    hz[q] = touch ? sz : 0.0;
    fx[q] = touch ? f.fx : 0.0;
    fy[q] = touch ? f.fy : 0.0;
    fz[q] = touch ? f.fz : 0.0;
    cx[q] = touch ? ny * f.tz - nz * f.ty : 0.0;
    cy[q] = touch ? nz * f.tx - nx * f.tz : 0.0;
    cz[q] = touch ? nx * f.ty - ny * f.tx : 0.0;
  }
  return contacts;
}

// The pair pass for each coefficient source, compiled for the baseline x86-64 and, dispatched at
// run time, for AVX-512 (x86-64-v4), where the flat loop above runs eight pairs at a time.
// Without FMA contraction and fast-math both give the same bits (IEEE operations lane by lane).
std::int64_t pair_forces(const Particles &p, PairList &list, const UniformCoefficients &c,
                         double dt);
std::int64_t pair_forces(const Particles &p, PairList &list, const SpeciesCoefficients &c,
                         double dt);
std::int64_t pair_forces(const Particles &p, PairList &list, const PairwiseCoefficients &c,
                         double dt);
// Whether pair_forces runs the AVX-512 build on this machine.
bool pair_forces_use_avx512();

// Contact of grain i with a body; adds to (f, t) and to the body's total. Returns true if in
// contact. n points from the body into the grain, the body moves at (bvx, bvy, 0).
template <class Coef>
[[gnu::always_inline]] inline bool
body_contact(const Coef &coef, std::uint32_t i, double delta, double nx, double ny, double nz,
             double bvx, double bvy, const double *v, const double *w, double r, double *h,
             double dt, double *f, double *t, double *body_total, double *on_grain) {
  if (delta <= 0.0) {
    h[0] = h[1] = h[2] = 0.0;
    on_grain[0] = on_grain[1] = on_grain[2] = 0.0;
    return false;
  }
  const double vrx = v[0] - bvx - r * (w[1] * nz - w[2] * ny);
  const double vry = v[1] - bvy - r * (w[2] * nx - w[0] * nz);
  const double vrz = v[2] - r * (w[0] * ny - w[1] * nx);
  const ContactOutput c =
      hertz_mindlin(coef.body(i), delta, nx, ny, nz, vrx, vry, vrz, h[0], h[1], h[2], dt);
  f[0] += c.fx;
  f[1] += c.fy;
  f[2] += c.fz;
  // Torque on the grain: (-r n) x Ft.
  t[0] -= r * (ny * c.tz - nz * c.ty);
  t[1] -= r * (nz * c.tx - nx * c.tz);
  t[2] -= r * (nx * c.ty - ny * c.tx);
  body_total[0] -= c.fx;
  body_total[1] -= c.fy;
  body_total[2] -= c.fz;
  on_grain[0] = c.fx;
  on_grain[1] = c.fy;
  on_grain[2] = c.fz;
  return true;
}

inline void store_body(BodyHistory &bh, std::size_t i, const double h[3], const double on[3]) {
  bh.sx[i] = h[0];
  bh.sy[i] = h[1];
  bh.sz[i] = h[2];
  bh.fx[i] = on[0];
  bh.fy[i] = on[1];
  bh.fz[i] = on[2];
}

// Sum the pair forces onto the particles, add rigid-body contacts and gravity (per group).
// `partial` is scratch for the per-block body totals (kept by the caller: no allocation per step).
// Torques: both grains of a pair receive -r (n x Ft) (SPEC §2 lever arm r, as LAMMPS and
// LIGGGHTS), so the pair stores n x Ft once.
template <class Coef>
BodyForces reduce_forces(Particles &p, const PairList &list, const Box &box, const Bodies &bodies,
                         std::vector<BodyHistory> &body_hist, const std::vector<Group> &groups,
                         const double gravity[3], const Coef &coef, double dt,
                         std::vector<BodyForces> &partial) {
  const std::size_t n = p.size();
  const std::size_t nblocks = (n + kReductionBlock - 1) / kReductionBlock;
  partial.assign(nblocks, BodyForces{});
  const std::size_t nw = bodies.walls.size();
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    BodyForces &acc = partial[b];
    const std::size_t end = std::min(n, (b + 1) * kReductionBlock);
    for (std::size_t i = b * kReductionBlock; i < end; ++i) {
      double f[3] = {0, 0, 0}, c[3] = {0, 0, 0};
      for (std::uint32_t q = list.offset[i]; q < list.offset[i + 1]; ++q) {
        f[0] += list.fx[q];
        f[1] += list.fy[q];
        f[2] += list.fz[q];
        c[0] += list.cx[q];
        c[1] += list.cy[q];
        c[2] += list.cz[q];
      }
      for (std::uint32_t r = list.rev_offset[i]; r < list.rev_offset[i + 1]; ++r) {
        const std::uint32_t q = list.rev_pair[r];
        f[0] -= list.fx[q];
        f[1] -= list.fy[q];
        f[2] -= list.fz[q];
        c[0] += list.cx[q];
        c[1] += list.cy[q];
        c[2] += list.cz[q];
      }
      const double ri = p.radius[i];
      double t[3] = {-ri * c[0], -ri * c[1], -ri * c[2]};
      const double v[3] = {p.vx[i], p.vy[i], p.vz[i]}, w[3] = {p.wx[i], p.wy[i], p.wz[i]};
      for (std::size_t k = 0; k < nw; ++k) {
        const PlaneWall &wall = bodies.walls[k];
        const double gap = wall.up ? p.z[i] - wall.height : wall.height - p.z[i];
        BodyHistory &bh = body_hist[k];
        double h[3] = {bh.sx[i], bh.sy[i], bh.sz[i]}, on[3];
        if (body_contact(coef, std::uint32_t(i), ri - gap, 0.0, 0.0, wall.up ? 1.0 : -1.0,
                         wall.vx, wall.vy, v, w, ri, h, dt, f, t, acc.force[k].data(), on))
          ++acc.contacts[k];
        store_body(bh, i, h, on);
      }
      if (bodies.has_cylinder) {
        const Cylinder &cyl = bodies.cylinder;
        const double dx = box.min_image(0, p.x[i] - cyl.cx), dz = p.z[i] - cyl.cz;
        const double rho2 = dx * dx + dz * dz, reach = cyl.radius + ri;
        BodyHistory &bh = body_hist[nw];
        double h[3] = {bh.sx[i], bh.sy[i], bh.sz[i]}, on[3] = {0, 0, 0};
        if (rho2 < reach * reach) {
          const double rho = std::sqrt(rho2);
          if (body_contact(coef, std::uint32_t(i), reach - rho, dx / rho, 0.0, dz / rho, 0.0, 0.0,
                           v, w, ri, h, dt, f, t, acc.force[nw].data(), on))
            ++acc.contacts[nw];
        } else {
          h[0] = h[1] = h[2] = 0.0;
        }
        store_body(bh, i, h, on);
      }
      const Group &g = groups[p.group[i]];
      if (g.gravity) {
        const double m = 1.0 / p.inv_mass[i];
        f[0] += m * gravity[0];
        f[1] += m * gravity[1];
        f[2] += m * gravity[2];
      }
      p.fx[i] = f[0];
      p.fy[i] = f[1];
      p.fz[i] = f[2];
      p.tx[i] = t[0];
      p.ty[i] = t[1];
      p.tz[i] = t[2];
    }
  }
  BodyForces total;
  for (const BodyForces &part : partial)
    for (std::size_t k = 0; k < kMaxBodies; ++k) {
      for (int a = 0; a < 3; ++a) total.force[k][a] += part.force[k][a];
      total.contacts[k] += part.contacts[k];
    }
  return total;
}

} // namespace granlift
