#include "granlift/integrate/verlet.hpp"

#include <algorithm>
#include <vector>

namespace granlift {

namespace {
// How far ahead the drift fetches the grain arrays and loads it streams: the drift inside the
// pair pass is the first to touch a block's grains in a step, and the hardware prefetcher
// alone does not keep up with its fifteen or so streams once they live in memory.
constexpr std::size_t kPrefetchGrains = 32;

// Forces and torque of grain i as the kick reads them: from the particle store, or from the
// summed loads; `prefetch(i, n)` asks for what grain i + kPrefetchGrains will need.
struct FromStore {
  const Particles &p;
  double f(std::size_t i, int a) const { return a == 0 ? p.fx[i] : a == 1 ? p.fy[i] : p.fz[i]; }
  double t(std::size_t i, int a) const { return a == 0 ? p.tx[i] : a == 1 ? p.ty[i] : p.tz[i]; }
  void prefetch(std::size_t i, std::size_t n) const {
    if (i % 8 == 0)
      for (const std::vector<double> *a : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz})
        __builtin_prefetch(a->data() + std::min(i + kPrefetchGrains, n - 1), 0);
  }
};
struct FromLoads {
  const GrainLoad *load;
  double f(std::size_t i, int a) const { return load[i].f[a]; }
  double t(std::size_t i, int a) const { return load[i].t[a]; }
  void prefetch(std::size_t i, std::size_t n) const {
    // One line per grain: eight grains (512 B) ahead.
    __builtin_prefetch(load + std::min(i + 8, n - 1), 1);
  }
};

// The grain arrays drift_rows reads and writes, for grain i + kPrefetchGrains (at most n - 1),
// once per cache line of each array.
inline void prefetch_grains(const Particles &p, const double *ref_x, const double *ref_y,
                            const double *ref_z, std::size_t i, std::size_t n) {
  if (i % 8 != 0)
    return;
  const std::size_t k = std::min(i + kPrefetchGrains, n - 1);
  for (const std::vector<double> *a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz})
    __builtin_prefetch(a->data() + k, 1);
  // The radius for body_rows, which follows the drift over the same rows.
  for (const double *a : {p.inv_mass.data(), p.inv_inertia.data(), p.radius.data()})
    __builtin_prefetch(a + k, 0);
  if (ref_x)
    for (const double *a : {ref_x, ref_y, ref_z})
      __builtin_prefetch(a + k, 0);
}

template <class F>
[[gnu::always_inline]] inline void kick_one_free(Particles &p, std::size_t i, double h,
                                                 const F &src) {
  const double hm = h * p.inv_mass[i], hi = h * p.inv_inertia[i];
  p.vx[i] += hm * src.f(i, 0);
  p.vy[i] += hm * src.f(i, 1);
  p.vz[i] += hm * src.f(i, 2);
  p.wx[i] += hi * src.t(i, 0);
  p.wy[i] += hi * src.t(i, 1);
  p.wz[i] += hi * src.t(i, 2);
}

template <class F>
[[gnu::always_inline]] inline void kick_one(Particles &p, const Group &g, std::size_t i, double h,
                                            const F &src) {
  const double hm = h * p.inv_mass[i];
  switch (g.motion) {
  case Motion::free:
    kick_one_free(p, i, h, src);
    break;
  case Motion::prescribed:
    p.vx[i] = g.velocity[0];
    p.vy[i] = g.velocity[1];
    p.vz[i] = g.velocity[2];
    p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
    break;
  case Motion::lid:
    p.vx[i] = g.velocity[0];
    p.vy[i] = g.velocity[1];
    p.vz[i] += hm * src.f(i, 2);
    p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
    break;
  }
}

// Grains are integrated in blocks; a block whose grains all belong to one group runs a loop
// without the per-grain switch on the motion (the same operations, so the same bits).
constexpr std::size_t kBlock = 512;

// The group shared by every grain of [i0, i1), or -1.
int block_group(const Particles &p, std::size_t i0, std::size_t i1) {
  const std::uint8_t g = p.group[i0];
  bool same = true;
  for (std::size_t i = i0; i < i1; ++i)
    same &= p.group[i] == g;
  return same ? int(g) : -1;
}

// body(kick_i) for rows [i0, i1), kick_i(i) kicking grain i: without the per-grain switch on
// the motion when all the rows belong to one free group.
template <class Src, class Body>
void with_kick(Particles &p, const std::vector<Group> &groups, double h, const Src &src,
               std::size_t i0, std::size_t i1, Body &&body) {
  const int g = i0 < i1 ? block_group(p, i0, i1) : -1;
  if (g >= 0 && groups[g].motion == Motion::free)
    body([&](std::size_t i) { kick_one_free(p, i, h, src); });
  else
    body([&](std::size_t i) { kick_one(p, groups[p.group[i]], i, h, src); });
}

// f(i0, i1) over the rows [0, n) in blocks of kBlock, in parallel.
template <class F> void for_blocks(std::size_t n, F &&f) {
  const std::size_t nb = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nb; ++b)
    f(b * kBlock, std::min(n, (b + 1) * kBlock));
}

// kick_drift of rows [i0, i1) after the optional closing kick of the previous step
// (`closing`); the displacements from ref are measured only if ref_x is given.
template <class Src>
DriftStats drift_rows(Particles &p, const std::vector<Group> &groups, double h, double dt,
                      const double *ref_x, const double *ref_y, const double *ref_z,
                      const Src &src, bool closing, std::size_t i0, std::size_t i1) {
  DriftStats st;
  const std::size_t n = p.size();
  with_kick(p, groups, h, src, i0, i1, [&](auto &&kick_i) {
    for (std::size_t i = i0; i < i1; ++i) {
      prefetch_grains(p, ref_x, ref_y, ref_z, i, n);
      src.prefetch(i, n);
      if (closing)
        kick_i(i);
      kick_i(i);
      st.speed2 = std::max(st.speed2, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      p.x[i] += dt * p.vx[i];
      p.y[i] += dt * p.vy[i];
      p.z[i] += dt * p.vz[i];
      if (ref_x) {
        const double dx = p.x[i] - ref_x[i], dy = p.y[i] - ref_y[i], dz = p.z[i] - ref_z[i];
        st.moved2 = std::max(st.moved2, dx * dx + dy * dy + dz * dz);
      }
    }
  });
  return st;
}

template <class Src>
DriftStats drift_pass(Particles &p, const std::vector<Group> &groups, double h, double dt,
                      const double *ref_x, const double *ref_y, const double *ref_z,
                      const Src &src, bool closing) {
  std::vector<DriftStats> part((p.size() + kBlock - 1) / kBlock);
  for_blocks(p.size(), [&](std::size_t i0, std::size_t i1) {
    part[i0 / kBlock] = drift_rows(p, groups, h, dt, ref_x, ref_y, ref_z, src, closing, i0, i1);
  });
  return max_of(part);
}
} // namespace

void kick(Particles &p, const std::vector<Group> &groups, double h) {
  for_blocks(p.size(), [&](std::size_t i0, std::size_t i1) {
    with_kick(p, groups, h, FromStore{p}, i0, i1, [&](auto &&kick_i) {
      for (std::size_t i = i0; i < i1; ++i)
        kick_i(i);
    });
  });
}

DriftStats kick_drift(Particles &p, const std::vector<Group> &groups, double h, double dt,
                      const double *ref_x, const double *ref_y, const double *ref_z) {
  return drift_pass(p, groups, h, dt, ref_x, ref_y, ref_z, FromStore{p}, false);
}

DriftStats kick_kick_drift(Particles &p, const std::vector<Group> &groups, double h, double dt,
                           const double *ref_x, const double *ref_y, const double *ref_z,
                           const std::vector<GrainLoad> &load) {
  return drift_pass(p, groups, h, dt, ref_x, ref_y, ref_z, FromLoads{load.data()}, true);
}

DriftStats kick_drift_rows(Particles &p, const std::vector<Group> &groups, double h, double dt,
                           const double *ref_x, const double *ref_y, const double *ref_z,
                           std::size_t i0, std::size_t i1) {
  return drift_rows(p, groups, h, dt, ref_x, ref_y, ref_z, FromStore{p}, false, i0, i1);
}

DriftStats kick_kick_drift_rows(Particles &p, const std::vector<Group> &groups, double h,
                                double dt, const double *ref_x, const double *ref_y,
                                const double *ref_z, const GrainLoad *load, std::size_t i0,
                                std::size_t i1) {
  return drift_rows(p, groups, h, dt, ref_x, ref_y, ref_z, FromLoads{load}, true, i0, i1);
}

DriftStats max_of(const std::vector<DriftStats> &parts) {
  DriftStats m;
  for (const DriftStats &s : parts) {
    m.moved2 = std::max(m.moved2, s.moved2);
    m.speed2 = std::max(m.speed2, s.speed2);
  }
  return m;
}

} // namespace granlift
