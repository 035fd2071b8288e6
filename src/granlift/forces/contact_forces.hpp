#pragma once
// The force stages of a step, all inside the pair pass (pair_forces): for each block of the
// pair list the rigid bodies and gravity start its grains' loads (body_rows), then its pairs
// are computed into the pair list and added to both grains, block by block in a fixed order.
// Every particle's force is a function of the state only, never of the thread count or
// schedule; rigid-body totals are summed per block of the list, in block order.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/core/box.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/forces/coefficients.hpp"
#include "granlift/geometry/distance.hpp"
#include "granlift/geometry/obstacles.hpp"
#include "granlift/neighbor/pair_list.hpp"

namespace granlift {

// Per grain and rigid body: the tangential and rolling springs, and the force the body exerted
// on the grain this step (zero out of contact, for the measurements). Permuted with the
// particles.
struct BodyHistory {
  std::vector<double> sx, sy, sz;
  std::vector<double> ux, uy, uz;
  std::vector<double> fx, fy, fz;
  // Derived, not state: per grain, 1 if its entries are known to be zero (body_rows then
  // leaves them alone while the grain does not touch the body). Emptied whenever the grains
  // are reordered or the arrays replaced; 0 (unknown) for grains added since.
  std::vector<std::uint8_t> known_zero;
  void resize(std::size_t n) { resize_fields(*this, n); }
};

// The state of BodyHistory, per grain (known_zero is derived and not listed).
template <> struct Fields<BodyHistory> {
  using H = BodyHistory;
  static constexpr auto all = std::tuple{
      Field<H, double>{&H::sx, {"sx", "m", "tangential spring of the grain on the body"}},
      Field<H, double>{&H::sy, {"sy", "m", "tangential spring of the grain on the body"}},
      Field<H, double>{&H::sz, {"sz", "m", "tangential spring of the grain on the body"}},
      Field<H, double>{&H::ux, {"ux", "m", "rolling spring of the grain on the body", kAddedLater}},
      Field<H, double>{&H::uy, {"uy", "m", "rolling spring of the grain on the body", kAddedLater}},
      Field<H, double>{&H::uz, {"uz", "m", "rolling spring of the grain on the body", kAddedLater}},
      Field<H, double>{&H::fx, {"fx", "N", "force of the body on the grain, this step"}},
      Field<H, double>{&H::fy, {"fy", "N", "force of the body on the grain, this step"}},
      Field<H, double>{&H::fz, {"fz", "N", "force of the body on the grain, this step"}},
  };
};

// The grains reordered, or some of them kept (`order`: the old row of each new row), with their
// rows of every body history; known_zero, derived from the old rows, is forgotten.
inline void permute_grains(Particles &p, std::vector<BodyHistory> &bodies,
                           const std::vector<std::uint32_t> &order) {
  p.permute(order);
  for (BodyHistory &h : bodies) {
    permute_fields(h, order);
    h.known_zero.clear();
  }
}

// The rigid bodies of a step: plane walls first, then the optional cylinder.
struct Bodies {
  std::vector<PlaneWall> walls;
  bool has_cylinder = false;
  Cylinder cylinder;
  std::size_t count() const { return walls.size() + (has_cylinder ? 1 : 0); }
};

inline constexpr std::size_t kMaxBodies = 4;

struct BodyForces {
  std::array<std::array<double, 3>, kMaxBodies> force{}; // force of the grains on each body
  std::int64_t contacts[kMaxBodies] = {};
};

// For each body k of `hist` in turn, the grains of rows [i0, i1) in contact with it (a force
// on the grain), in row order: their count, then each one's force on the grain (3 values),
// appended to `out`.
inline void append_body_contacts(const std::vector<BodyHistory> &hist, std::size_t i0,
                                 std::size_t i1, std::vector<double> &out) {
  for (const BodyHistory &h : hist) {
    const std::size_t count_at = out.size();
    out.push_back(0.0);
    for (std::size_t i = i0; i < i1; ++i)
      if (h.fx[i] != 0.0 || h.fy[i] != 0.0 || h.fz[i] != 0.0) {
        out.insert(out.end(), {h.fx[i], h.fy[i], h.fz[i]});
        out[count_at] += 1.0;
      }
  }
}

// The bodies' forces from lists of append_body_contacts (`bodies` bodies each, one list after
// another): each body's total, starting from zero, less each force on a grain in list order.
// Rows in row order, whatever blocks, threads or parts listed them: one sum, the same bits.
inline void sum_body_contacts(const std::vector<double> &lists, std::size_t bodies,
                              BodyForces &totals) {
  for (std::size_t k = 0; k < bodies; ++k)
    totals.force[k] = {0.0, 0.0, 0.0};
  for (std::size_t at = 0; at < lists.size();)
    for (std::size_t k = 0; k < bodies; ++k) {
      const std::size_t n = std::size_t(lists[at++]);
      for (std::size_t c = 0; c < n; ++c, at += 3)
        for (int a = 0; a < 3; ++a)
          totals.force[k][a] -= lists[at + a];
    }
}

// One pair of grains as the pair law reads it, per lane: the offset x_i - x_j (periodic image
// applied), the radii, v_i - v_j and both spins.
template <class T> struct GrainPair {
  Lane3<T> d;
  T ri, rj;
  Lane3<T> dv, wi, wj;
};

// Whether grains at offset d touch: |d|^2 < (ri + rj)^2 (false for a NaN).
template <class T>
[[gnu::always_inline]] inline auto pair_touch(const Lane3<T> &d, const T &ri, const T &rj) {
  const T rsum = ri + rj;
  return dot(d, d) < rsum * rsum;
}

// How many pairs of `topo` listed on the rows `rows` touch at the grains' positions now, at the
// separation the pair pass computes: over all rows, the count a pass returns.
inline std::int64_t touching_pairs(const Particles &p, const PairTopology &topo,
                                   RowRange rows = {}) {
  std::int64_t n = 0;
  const std::size_t end = std::min(rows.end, topo.rows());
  for (std::size_t i = rows.begin; i < end; ++i)
    for (std::uint32_t q = topo.offset[i]; q < topo.offset[i + 1]; ++q) {
      const std::uint32_t j = topo.j[q];
      const Lane3<double> d = {p.x[i] - p.x[j] + topo.shift_x[topo.image[q]],
                               p.y[i] - p.y[j] + topo.shift_y[topo.image[q]], p.z[i] - p.z[j]};
      n += pair_touch(d, p.radius[i], p.radius[j]) ? 1 : 0;
    }
  return n;
}

template <class T> struct PairForce {
  Lane3<T> f;   // force on i [N]
  Lane3<T> nft; // n x Ft [N]
  Lane3<T> mr;  // rolling torque on i [N m] (with `rolling`; zero otherwise)
};

// The pair law over lanes, as the baseline loop (compute_pair_forces) and the AVX-512 pass run
// it: the contact frame of the pair, then hertz_mindlin for the overlap where `touch` (from
// pair_touch) holds, 0 elsewhere (`linear`: the linear law; `u`, where given, the rolling
// spring: with the rolling resistance). The new springs are left in `s` and `u`; springs and
// outputs are zero where the pair does not touch.
template <class T, class M, class Coef>
[[gnu::always_inline]] inline PairForce<T> grain_pair(const Coef &c, const M &touch,
                                                      const GrainPair<T> &g, Lane3<T> &s,
                                                      const T &dt, bool linear,
                                                      Lane3<T> *u = nullptr) {
  const T r = lanes::sqrt(dot(g.d, g.d)), inv_r = T(1.0) / r;
  const Lane3<T> n = {g.d.x * inv_r, g.d.y * inv_r, g.d.z * inv_r};
  // Relative velocity of i to j at the contact point: v_i - v_j - (r_i w_i + r_j w_j) x n.
  const Lane3<T> o = {g.ri * g.wi.x + g.rj * g.wj.x, g.ri * g.wi.y + g.rj * g.wj.y,
                      g.ri * g.wi.z + g.rj * g.wj.z};
  const Lane3<T> on = cross(o, n);
  const Lane3<T> v = {g.dv.x - on.x, g.dv.y - on.y, g.dv.z - on.z};
  const T delta = lanes::select(touch, (g.ri + g.rj) - r, T(0.0));
  const Lane3<T> zero = {T(0.0), T(0.0), T(0.0)};
  // With the rolling part: the rolling velocity R* (w_i - w_j) x n, the torque on i R* n x Fr.
  Rolling<T> roll = {zero, zero, zero};
  T r_eff = T(0.0);
  if (u) {
    r_eff = g.ri * g.rj / (g.ri + g.rj);
    const Lane3<T> wn = cross(Lane3<T>{g.wi.x - g.wj.x, g.wi.y - g.wj.y, g.wi.z - g.wj.z}, n);
    roll = {{r_eff * wn.x, r_eff * wn.y, r_eff * wn.z}, *u, zero};
  }
  const ContactForce<T> f = hertz_mindlin(c, delta, n, v, s, dt, linear, u ? &roll : nullptr);
  s = select3(touch, s, zero);
  Lane3<T> mr = zero;
  if (u) {
    const Lane3<T> m = cross(n, roll.fr);
    *u = select3(touch, roll.u, zero);
    mr = select3(touch, Lane3<T>{r_eff * m.x, r_eff * m.y, r_eff * m.z}, zero);
  }
  return {select3(touch, f.f, zero), select3(touch, cross(n, f.ft), zero), mr};
}

// Force on i from pairs [q0, q1) of the list; returns the number of them in contact. One flat
// loop over pairs (not nested over i) so that it vectorises: no branch, the non-touching pairs
// are masked out by selects. The baseline pass runs it piece by piece (pair_forces_kernel.hpp);
// the AVX-512 build runs the same grain_pair on eight pairs at a time, with the same bits.
template <bool Rolling, class Coef>
[[gnu::always_inline]] inline std::int64_t pair_forces_of(const Particles &p, PairList &list,
                                                          const Coef &coef, double dt,
                                                          std::size_t q0, std::size_t q1) {
  const double *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const double *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data();
  const double *wx = p.wx.data(), *wy = p.wy.data(), *wz = p.wz.data();
  const double *rad = p.radius.data();
  const std::uint32_t *il = list.topo.i.data(), *jl = list.topo.j.data();
  const std::uint8_t *img = list.topo.image.data();
  double *hx = list.contacts.hx.data(), *hy = list.contacts.hy.data(),
         *hz = list.contacts.hz.data();
  double *fx = list.contacts.fx.data(), *fy = list.contacts.fy.data(),
         *fz = list.contacts.fz.data();
  double *nftx = list.contacts.nft_x.data(), *nfty = list.contacts.nft_y.data(),
         *nftz = list.contacts.nft_z.data();
  double *ux = list.contacts.ux.data(), *uy = list.contacts.uy.data(),
         *uz = list.contacts.uz.data();
  double *mrx = list.contacts.mr_x.data(), *mry = list.contacts.mr_y.data(),
         *mrz = list.contacts.mr_z.data();
  const double *shx = list.topo.shift_x, *shy = list.topo.shift_y;
  std::int64_t contacts = 0;
#pragma omp simd reduction(+ : contacts)
  for (std::size_t q = q0; q < q1; ++q) {
    const std::uint32_t i = il[q], j = jl[q];
    const GrainPair<double> g = {{x[i] - x[j] + shx[img[q]], y[i] - y[j] + shy[img[q]], z[i] - z[j]},
                                 rad[i],
                                 rad[j],
                                 {vx[i] - vx[j], vy[i] - vy[j], vz[i] - vz[j]},
                                 {wx[i], wy[i], wz[i]},
                                 {wx[j], wy[j], wz[j]}};
    const bool touch = pair_touch(g.d, g.ri, g.rj);
    contacts += touch ? 1 : 0;
    Lane3<double> s = {hx[q], hy[q], hz[q]};
    Lane3<double> u = {0.0, 0.0, 0.0};
    if constexpr (Rolling)
      u = {ux[q], uy[q], uz[q]};
    const PairForce<double> f =
        grain_pair(coef.pair(i, j), touch, g, s, dt, coef.linear, Rolling ? &u : nullptr);
    if constexpr (Rolling) {
      ux[q] = u.x, uy[q] = u.y, uz[q] = u.z;
      mrx[q] = f.mr.x, mry[q] = f.mr.y, mrz[q] = f.mr.z;
    }
    hx[q] = s.x;
    hy[q] = s.y;
    hz[q] = s.z;
    fx[q] = f.f.x;
    fy[q] = f.f.y;
    fz[q] = f.f.z;
    nftx[q] = f.nft.x;
    nfty[q] = f.nft.y;
    nftz[q] = f.nft.z;
  }
  return contacts;
}

template <class Coef>
[[gnu::always_inline]] inline std::int64_t compute_pair_forces(const Particles &p, PairList &list,
                                                               const Coef &coef, double dt,
                                                               std::size_t q0, std::size_t q1) {
  return coef.rolling ? pair_forces_of<true>(p, list, coef, dt, q0, q1)
                      : pair_forces_of<false>(p, list, coef, dt, q0, q1);
}

// What the pair pass calls for the rows [i0, i1) of block `block` of the list: `start` before
// any pair reaches them (it starts their loads: body_rows; a step may drift them first; the
// blocks holding a deferred pair's j by thread 0 before its other work, the others as the pass
// reaches them), and, if given, `finish` once all their pairs are in (a few blocks twice: the
// last call sees the final loads).
using BlockRows = std::function<void(std::size_t i0, std::size_t i1, std::size_t block)>;
struct BlockHooks {
  BlockRows start, finish;
};

// Scratch of the force stages, kept by the caller (no allocation per step).
struct ForceScratch {
  std::vector<GrainLoad> load;
  // Whether the pass must leave each pair's force and n x Ft in the pair list (for the
  // measurements). Without it the AVX-512 build skips those stores: they are most of what the
  // pass writes to memory.
  bool keep_pair_forces = true;
  // The AVX-512 build's records of each segment's first block (ARCHITECTURE.md "Determinism":
  // added to its own rows after the block before it), one buffer per segment, kept between
  // steps.
  std::vector<std::vector<GrainLoad>> first_block_records;
};

// The pair pass for each coefficient source: computes every pair of the list into it (springs,
// force on i, n x Ft) and adds the forces and torques to both grains (blocked_pair_pass in
// pair_forces_kernel.hpp: fixed order per grain, no atomics), calling the hooks for each block
// (BlockHooks; `start` is required). The totals are left in scratch.load
// (publish_loads or the closing kick of the step copies them into p.fx .. p.tz). Compiled for the
// baseline x86-64 and, dispatched at run time, for AVX-512 (x86-64-v4), eight pairs at a time; both
// give the same bits. Returns the number of pairs in contact.
std::int64_t pair_forces(Particles &p, PairList &list, const UniformCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks);
std::int64_t pair_forces(Particles &p, PairList &list, const SpeciesCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks);
std::int64_t pair_forces(Particles &p, PairList &list, const PairwiseCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks);
// Whether pair_forces runs the AVX-512 build on this machine.
bool pair_forces_use_avx512();

// Contact of grain i with a body; adds to (f, t) and gives the body's force on the grain.
// Returns true if in contact. n points from the body into the grain, the body moves at
// (bvx, bvy, 0) without turning. h: the tangential spring (h[0..2]) and the rolling one
// (h[3..5], with coef.rolling; R* = r on a body).
template <class Coef>
[[gnu::always_inline]] inline bool
body_contact(const Coef &coef, std::uint32_t i, double delta, double nx, double ny, double nz,
             double bvx, double bvy, const double *v, const double *w, double r, double *h,
             double dt, double *f, double *t, double *on_grain) {
  if (delta <= 0.0) {
    h[0] = h[1] = h[2] = h[3] = h[4] = h[5] = 0.0;
    on_grain[0] = on_grain[1] = on_grain[2] = 0.0;
    return false;
  }
  const Lane3<double> n = {nx, ny, nz};
  // Velocity of the grain's contact point relative to the body: v - v_body - r w x n.
  const Lane3<double> wn = cross(Lane3<double>{w[0], w[1], w[2]}, n);
  const Lane3<double> vr = {v[0] - bvx - r * wn.x, v[1] - bvy - r * wn.y, v[2] - r * wn.z};
  Lane3<double> s = {h[0], h[1], h[2]};
  Rolling<double> roll = {{r * wn.x, r * wn.y, r * wn.z}, {h[3], h[4], h[5]}, {0.0, 0.0, 0.0}};
  const ContactForce<double> c = hertz_mindlin(coef.body(i), delta, n, vr, s, dt, coef.linear,
                                               coef.rolling ? &roll : nullptr);
  h[0] = s.x;
  h[1] = s.y;
  h[2] = s.z;
  if (coef.rolling) {
    // Torque on the grain: r n x Fr.
    const Lane3<double> m = cross(n, roll.fr);
    h[3] = roll.u.x, h[4] = roll.u.y, h[5] = roll.u.z;
    t[0] += r * m.x, t[1] += r * m.y, t[2] += r * m.z;
  }
  f[0] += c.f.x;
  f[1] += c.f.y;
  f[2] += c.f.z;
  // Torque on the grain: (-r n) x Ft.
  const Lane3<double> nft = cross(n, c.ft);
  t[0] -= r * nft.x;
  t[1] -= r * nft.y;
  t[2] -= r * nft.z;
  on_grain[0] = c.f.x;
  on_grain[1] = c.f.y;
  on_grain[2] = c.f.z;
  return true;
}

inline void store_body(BodyHistory &bh, std::size_t i, const double h[6], const double on[3]) {
  bh.sx[i] = h[0];
  bh.sy[i] = h[1];
  bh.sz[i] = h[2];
  bh.ux[i] = h[3];
  bh.uy[i] = h[4];
  bh.uz[i] = h[5];
  bh.fx[i] = on[0];
  bh.fy[i] = on[1];
  bh.fz[i] = on[2];
}

// Body k's rows [i0, i1) in runs of kBodyRun: a run none of whose grains `reaches` the body
// (a cheap test, true for a NaN where the contact law must see it) and whose histories with it
// are all known to be zero is skipped whole; otherwise `each(i)` for every grain. The runs are
// taken 64 at a time: first which of them to visit, fetching their history lines, then the
// visits. A block's runs near a body are a few lines of each history array that the hardware
// prefetcher does not foresee; fetched together, they arrive together instead of one after
// the other.
template <class Reaches, class Each>
[[gnu::always_inline]] inline void visit_body_runs(BodyHistory &hist, std::size_t i0,
                                                   std::size_t i1, Reaches &&reaches, Each &&each) {
  constexpr std::size_t kBodyRun = 32, kRunGroup = 64;
  static_assert(kRunGroup <= 64, "one bit of `visit` per run of the group");
  const std::uint8_t *kz = hist.known_zero.data();
  for (std::size_t g = i0; g < i1; g += kBodyRun * kRunGroup) {
    const std::size_t g1 = std::min(i1, g + kBodyRun * kRunGroup);
    std::uint64_t visit = 0;
    for (std::size_t a = g, r = 0; a < g1; a += kBodyRun, ++r) {
      const std::size_t b = std::min(g1, a + kBodyRun);
      bool skip = true;
      for (std::size_t i = a; i < b; ++i)
        skip &= !reaches(i) & (kz[i] != 0);
      if (skip)
        continue;
      visit |= std::uint64_t(1) << r;
      for_each_field(hist, [a, b](const FieldInfo &, std::vector<double> &h) {
        for (std::size_t i = a; i < b; i += 8)
          __builtin_prefetch(h.data() + i, 1);
        __builtin_prefetch(h.data() + b - 1, 1);
      });
    }
    for (; visit != 0; visit &= visit - 1) {
      const std::size_t a = g + kBodyRun * std::size_t(__builtin_ctzll(visit));
      for (std::size_t i = a, b = std::min(g1, a + kBodyRun); i < b; ++i)
        each(i);
    }
  }
}

// Gravity on rows [i0, i1), per group, after the bodies.
inline void add_gravity(const Particles &p, const std::vector<Group> &groups,
                        const double gravity[3], GrainLoad *load, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) {
    if (!groups[p.group[i]].gravity)
      continue;
    const double m = 1.0 / p.inv_mass[i];
    load[i].f[0] += m * gravity[0];
    load[i].f[1] += m * gravity[1];
    load[i].f[2] += m * gravity[2];
  }
}

// Start the loads of rows [i0, i1) with the force and torque of the rigid bodies and gravity
// (per group), counting in `acc` the grains in contact with each body (their forces on the
// bodies are summed from the body histories: sum_body_contacts); the pair pass adds the
// grain-grain contacts afterwards. Each grain adds its bodies in order (walls, then the
// cylinder), then gravity. A grain away from a body whose history with it is known to be zero
// reads and writes nothing of it.
template <class Coef>
void body_rows(const Particles &p, const Box &box, const Bodies &bodies,
               std::vector<BodyHistory> &body_hist, const std::vector<Group> &groups,
               const double gravity[3], const Coef &coef, double dt, GrainLoad *load,
               std::size_t i0, std::size_t i1, BodyForces &acc) {
  const std::size_t nw = bodies.walls.size();
  const double *z = p.z.data(), *rad = p.radius.data();
  for (std::size_t i = i0; i < i1; ++i)
    load[i] = {{0, 0, 0}, {0, 0, 0}, {0, 0}};
  // Grain i and body k with overlap delta (not > 0: apart, or NaN: through the contact law).
  const auto contact = [&](std::size_t i, std::size_t k, double delta, double nx, double nz,
                           double bvx, double bvy) {
    BodyHistory &bh = body_hist[k];
    if (delta <= 0.0) {
      if (!bh.known_zero[i]) {
        for_each_field(bh, [i](const FieldInfo &, std::vector<double> &a) { a[i] = 0.0; });
        bh.known_zero[i] = 1;
      }
      return;
    }
    const double v[3] = {p.vx[i], p.vy[i], p.vz[i]}, w[3] = {p.wx[i], p.wy[i], p.wz[i]};
    double h[6] = {bh.sx[i], bh.sy[i], bh.sz[i], bh.ux[i], bh.uy[i], bh.uz[i]}, on[3];
    if (body_contact(coef, std::uint32_t(i), delta, nx, 0.0, nz, bvx, bvy, v, w, rad[i], h, dt,
                     load[i].f, load[i].t, on))
      ++acc.contacts[k];
    store_body(bh, i, h, on);
    bh.known_zero[i] = 0;
  };
  for (std::size_t k = 0; k < nw; ++k) {
    const PlaneWall &wall = bodies.walls[k];
    // r - wall_gap, the normal read once: a store in the pass could alias the wall's flag.
    const double sign = wall_normal_z(wall);
    const auto overlap = [&](std::size_t i) { return rad[i] - sign * wall_offset(wall, z[i]); };
    visit_body_runs(
        body_hist[k], i0, i1, [&](std::size_t i) { return !(overlap(i) <= 0.0); },
        [&](std::size_t i) { contact(i, k, overlap(i), 0.0, sign, wall.vx, wall.vy); });
  }
  if (bodies.has_cylinder) {
    const Cylinder &cyl = bodies.cylinder;
    const auto axis = [&](std::size_t i) { return cylinder_offset(box, cyl, p.x[i], z[i]); };
    const auto reach = [&](std::size_t i) { return cyl.radius + rad[i]; };
    visit_body_runs(
        body_hist[nw], i0, i1, [&](std::size_t i) { return axis(i).within(reach(i)); },
        [&](std::size_t i) {
          const AxisOffset a = axis(i);
          if (!a.within(reach(i)))
            return contact(i, nw, 0.0, 0.0, 0.0, 0.0, 0.0);
          const double rho = a.dist();
          contact(i, nw, reach(i) - rho, a.nx(rho), a.nz(rho), 0.0, 0.0);
        });
  }
  add_gravity(p, groups, gravity, load, i0, i1);
}

// The per-block contact counts of the bodies, summed.
inline BodyForces sum_body_counts(const std::vector<BodyForces> &partial) {
  BodyForces total;
  for (const BodyForces &part : partial)
    for (std::size_t k = 0; k < kMaxBodies; ++k)
      total.contacts[k] += part.contacts[k];
  return total;
}

} // namespace granlift
