#pragma once
// Shared set-up for the invariance tests: small particle sets, the state of a simulation in
// id order, and bitwise / relative comparisons that name the first difference.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "granlift/core/box.hpp"
#include "granlift/core/material.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/simulation.hpp"

namespace granlift::test {

using granlift::make_box;

// Group with a velocity imposed (prescribed: all components; lid: x, y), gravity off.
inline Group kinematic_group(Motion motion, double vx, double vy = 0, double vz = 0) {
  Group g;
  g.motion = motion;
  g.velocity[0] = vx;
  g.velocity[1] = vy;
  g.velocity[2] = vz;
  g.gravity = false;
  return g;
}

inline void add_grain(Particles &p, std::int64_t id, std::array<double, 3> x,
                      std::array<double, 3> v = {0, 0, 0}, std::array<double, 3> w = {0, 0, 0},
                      std::uint8_t group = 0, double diameter = Material{}.diameter,
                      double density = Material{}.density) {
  p.push_back(id, x.data(), v.data(), w.data(), diameter, density, group);
}

// Per-grain state, one row per grain, rows sorted by id (array indices are temporary).
constexpr int kStateFields = 15;
inline const char *const kStateNames[kStateFields] = {
    "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz", "tx", "ty", "tz"};
struct GrainState {
  std::int64_t id;
  std::array<double, kStateFields> v;
};

inline std::vector<GrainState> state_by_id(const Particles &p) {
  std::vector<GrainState> s(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    s[i] = {p.id[i],
            {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.fx[i],
             p.fy[i], p.fz[i], p.tx[i], p.ty[i], p.tz[i]}};
  std::sort(s.begin(), s.end(),
            [](const GrainState &a, const GrainState &b) { return a.id < b.id; });
  return s;
}
inline std::vector<GrainState> state_by_id(const Simulation &sim) {
  return state_by_id(sim.particles());
}

// The same 64 bits, except that zeros of either sign count as equal: the spring of b relative
// to a is the negated spring of a relative to b, so a pair whose owner changes at a rebuild may
// hold -0 where its twin holds +0. They are the same number, and no operation in the engine
// (+, -, *, /, sqrt, fabs, comparisons) turns them into different non-zero results.
inline bool same_bits(double a, double b) {
  if (a == 0.0 && b == 0.0)
    return true;
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

inline std::string hex(double a) { return fmt::format("{:a}", a); }

// Bitwise equality of two states (same ids, every field the same 64 bits). On failure names
// the number of differing grains, the first one, and the largest relative difference.
inline ::testing::AssertionResult bitwise_equal(const std::vector<GrainState> &a,
                                                const std::vector<GrainState> &b,
                                                int fields = kStateFields) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure()
           << "grain counts differ: " << a.size() << " vs " << b.size();
  std::size_t differing = 0;
  std::string first;
  double worst = 0;
  std::string worst_what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].id != b[k].id)
      return ::testing::AssertionFailure()
             << "ids differ at row " << k << ": " << a[k].id << " vs " << b[k].id;
    bool any = false;
    for (int f = 0; f < fields; ++f) {
      const double u = a[k].v[f], w = b[k].v[f];
      if (same_bits(u, w))
        continue;
      any = true;
      if (first.empty())
        first = fmt::format("id {} {}: {} ({}) vs {} ({})", a[k].id, kStateNames[f], u, hex(u), w,
                            hex(w));
      const double rel = std::fabs(u - w) / std::max({std::fabs(u), std::fabs(w), 1e-300});
      if (rel > worst) {
        worst = rel;
        worst_what = fmt::format("id {} {}", a[k].id, kStateNames[f]);
      }
    }
    differing += any;
  }
  if (differing == 0)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << differing << " of " << a.size() << " grains differ; first: " << first
         << "; largest relative difference " << worst << " (" << worst_what << ")";
}

inline ::testing::AssertionResult bitwise_equal(const std::array<double, 3> &a,
                                                const std::array<double, 3> &b) {
  for (int k = 0; k < 3; ++k)
    if (!same_bits(a[k], b[k]))
      return ::testing::AssertionFailure() << fmt::format("component {}: {} ({}) vs {} ({})", k,
                                                          a[k], hex(a[k]), b[k], hex(b[k]));
  return ::testing::AssertionSuccess();
}

inline std::array<double, 3> negated(std::array<double, 3> a) { return {-a[0], -a[1], -a[2]}; }
inline double norm(const std::array<double, 3> &a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

// |a - b| <= rel * max(|a|, |b|, floor) for two vectors; floor sets the scale of vectors that
// are zero in exact arithmetic (so round-off on them is not divided by ~0).
inline ::testing::AssertionResult near_rel(const std::array<double, 3> &a,
                                           const std::array<double, 3> &b, double rel, double floor,
                                           const std::string &what) {
  const std::array<double, 3> d{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  const double scale = std::max({norm(a), norm(b), floor});
  if (norm(d) <= rel * scale)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << fmt::format("{}: ({}, {}, {}) vs ({}, {}, {}), |difference| / scale = {:.3e} > {:.1e}",
                        what, a[0], a[1], a[2], b[0], b[1], b[2], norm(d) / scale, rel);
}

// Largest relative difference of one field over all grains (diagnostics), scaled by the
// largest magnitude of that field in `a`.
inline double max_field_diff(const std::vector<GrainState> &a, const std::vector<GrainState> &b,
                             int field) {
  double scale = 0, worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    scale = std::max(scale, std::fabs(a[k].v[field]));
    worst = std::max(worst, std::fabs(a[k].v[field] - b[k].v[field]));
  }
  return scale > 0 ? worst / scale : worst;
}

// `n` grains of diameter d stacked in layers 1.02 d apart, each layer a square lattice (spacing
// at least 1.1 d) filling the x-y section of `region` with a random in-plane jitter of 0.04 d,
// from z = region.lo + 0.6 d up; random velocities (up to 0.02 m/s) and spins (up to 10
// rad/s). Under gravity the jittered stack collapses into a dense random bed. Ids are shuffled
// so that array order is not id order.
inline Particles random_lattice(const Box &region, std::size_t n, unsigned seed,
                                const Material &mat = Material{}) {
  const double d = mat.diameter;
  const int nx = int(std::floor(region.length(0) / (1.1 * d)));
  const int ny = int(std::floor(region.length(1) / (1.1 * d)));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::int64_t> ids(n);
  std::iota(ids.begin(), ids.end(), std::int64_t(1));
  std::shuffle(ids.begin(), ids.end(), rng);
  Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    const int ix = int(k % nx), iy = int((k / nx) % ny), iz = int(k / (std::size_t(nx) * ny));
    const std::array<double, 3> x{
        region.lo[0] + (ix + 0.5) * region.length(0) / nx + 0.04 * d * u(rng),
        region.lo[1] + (iy + 0.5) * region.length(1) / ny + 0.04 * d * u(rng),
        region.lo[2] + 0.6 * d + iz * 1.02 * d};
    add_grain(p, ids[k], x, {0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng)},
              {10 * u(rng), 10 * u(rng), 10 * u(rng)}, 0, d, mat.density);
  }
  return p;
}

// A square fence of nearly touching grains (diameter d, in group `group`, which the caller makes
// prescribed at rest): centres on the four lines x = lo[0], x = hi[0], y = lo[1], y = hi[1] of
// `fence`, spaced at least d along them, in layers 1.01 d apart from z = fence.lo[2] + d/2 to
// fence.hi[2]. Same-size grains cannot pass between them. Ids count up from `first_id`.
inline void add_fence(Particles &p, const Box &fence, std::int64_t first_id, std::uint8_t group,
                      const Material &mat = Material{}) {
  const double d = mat.diameter;
  const int nx = int(std::floor(fence.length(0) / d)), ny = int(std::floor(fence.length(1) / d));
  const double sx = fence.length(0) / nx, sy = fence.length(1) / ny;
  std::int64_t id = first_id;
  for (double z = fence.lo[2] + 0.5 * d; z <= fence.hi[2]; z += 1.01 * d) {
    for (int i = 0; i < nx; ++i) { // each side from one corner, the next side takes the next
      add_grain(p, id++, {fence.lo[0] + i * sx, fence.lo[1], z}, {}, {}, group, d, mat.density);
      add_grain(p, id++, {fence.hi[0] - i * sx, fence.hi[1], z}, {}, {}, group, d, mat.density);
    }
    for (int j = 0; j < ny; ++j) {
      add_grain(p, id++, {fence.hi[0], fence.lo[1] + j * sy, z}, {}, {}, group, d, mat.density);
      add_grain(p, id++, {fence.lo[0], fence.hi[1] - j * sy, z}, {}, {}, group, d, mat.density);
    }
  }
}

// True if every grain lies at least one radius inside the periodic faces: no pair then
// reaches across them and no position is ever wrapped.
inline bool clear_of_periodic_faces(const Particles &p, const Box &box) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 2; ++a) {
      const double c = a == 0 ? p.x[i] : p.y[i];
      if (c < box.lo[a] + p.radius[i] || c > box.hi[a] - p.radius[i])
        return false;
    }
  return true;
}

// The benchmark bed (perf/bench_bed.hpp: box 0.06 x 0.015 x 0.08, 15,960 grains) and its box.
inline Box bench_box() { return make_box(0.06, 0.015, 0.08); }
inline Particles bench_bed() {
  return granlift::bench_bed();
}

// The grains of `p` for which keep(i) is true, in their original order.
template <class Keep> Particles select(const Particles &p, Keep &&keep) {
  Particles out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!keep(i))
      continue;
    const double x[3] = {p.x[i], p.y[i], p.z[i]}, v[3] = {p.vx[i], p.vy[i], p.vz[i]},
                 w[3] = {p.wx[i], p.wy[i], p.wz[i]};
    out.push_back(p.id[i], x, v, w, 2 * p.radius[i], p.density[i], p.group[i]);
  }
  return out;
}

// The bed of the thread and restart tests: the benchmark bed below z = 4.5 mm (3 layers, about
// 1300 grains), dragged by the bottom wall at 0.01 m/s in x past a cylinder (axis along y at
// x = 30 mm, z = 2.4 mm, radius 1.5 mm), without the grains that overlap the cylinder by more
// than 10 um; the ones left overlapping less start in contact with it. The cut bed springs up
// at first (its bottom was compressed by the overburden): many rebuilds and re-sorts.
// `rolling_friction`: the material's mu_r (0: the paper's model).
inline SimulationSetup dragged_slab_setup(double rolling_friction = 0.0) {
  SimulationSetup s;
  s.material.rolling_friction = rolling_friction;
  s.box = bench_box();
  s.walls = {PlaneWall{0.0, true, 0.01, 0.0}};
  s.cylinder = Cylinder{0.03, 2.4e-3, 1.5e-3};
  return s;
}
inline Particles dragged_slab() {
  const Particles all = bench_bed();
  const Cylinder c = *dragged_slab_setup().cylinder;
  return select(all, [&](std::size_t i) {
    const double reach = c.radius + all.radius[i];
    return all.z[i] < 4.5e-3 && std::hypot(all.x[i] - c.cx, all.z[i] - c.cz) > reach - 1e-5;
  });
}

} // namespace granlift::test
