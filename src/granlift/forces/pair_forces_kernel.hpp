#pragma once
// The pair pass, instantiated once per instruction set (pair_forces.cpp for the baseline,
// pair_forces_avx512.cpp compiled for x86-64-v4). Include only from those files and tests.
#include <algorithm>

#include "granlift/forces/blocked_pass.hpp"

namespace granlift::detail {

// Pair q's force and torque on its grain j: f_j -= f, t_j += (-r_j) (n x Ft), and with
// `rolling` t_j -= the rolling torque on i.
[[gnu::always_inline]] inline void add_to_j(GrainLoad *load, const double *rad,
                                            const PairList &list, std::size_t q, bool rolling) {
  GrainLoad &lj = load[list.topo.j[q]];
  const double mrj = -rad[list.topo.j[q]];
  lj.f[0] -= list.contacts.fx[q];
  lj.f[1] -= list.contacts.fy[q];
  lj.f[2] -= list.contacts.fz[q];
  lj.t[0] += mrj * list.contacts.nft_x[q];
  lj.t[1] += mrj * list.contacts.nft_y[q];
  lj.t[2] += mrj * list.contacts.nft_z[q];
  if (rolling) {
    lj.t[0] -= list.contacts.mr_x[q];
    lj.t[1] -= list.contacts.mr_y[q];
    lj.t[2] -= list.contacts.mr_z[q];
  }
}

// Add the per-pair forces of pairs [q0, q1) to both grains' loads: f_i += f, f_j -= f, and
// each grain the torque -r (n x Ft), written as (-r) (n x Ft) (the same bits). The pairs of
// one row are summed in registers and added to grain i once (a chain of stores and reloads of
// the same grain would serialise the loop). pair_forces_avx512.cpp does the same operations
// in the same order on whole cache lines. Grain j is left out where it lies outside the
// window [lo, hi) (a deferred pair: add_deferred_pairs adds it; or a pair to a segment's first
// block, added later: BlockedPass), grain i without `add_i`. With `rolling` each grain's
// rolling torques follow (i: + the sum of its row's, after the rest; j: - each).
[[gnu::always_inline]] inline void add_pair_forces(GrainLoad *load, const double *rad,
                                                   const PairList &list, std::size_t q0,
                                                   std::size_t q1, std::uint32_t lo,
                                                   std::uint32_t hi, bool rolling,
                                                   bool add_i = true) {
  const double *pfx = list.contacts.fx.data(), *pfy = list.contacts.fy.data(),
               *pfz = list.contacts.fz.data();
  const double *pcx = list.contacts.nft_x.data(), *pcy = list.contacts.nft_y.data(),
               *pcz = list.contacts.nft_z.data();
  const std::uint32_t *jl = list.topo.j.data();
  std::size_t q = q0;
  while (q < q1) {
    const std::uint32_t i = list.topo.i[q];
    const std::size_t row_end = std::min<std::size_t>(q1, list.topo.offset[i + 1]);
    double f[3] = {0, 0, 0}, c[3] = {0, 0, 0}, m[3] = {0, 0, 0};
    for (; q < row_end; ++q) {
      f[0] += pfx[q];
      f[1] += pfy[q];
      f[2] += pfz[q];
      c[0] += pcx[q];
      c[1] += pcy[q];
      c[2] += pcz[q];
      if (rolling) {
        m[0] += list.contacts.mr_x[q];
        m[1] += list.contacts.mr_y[q];
        m[2] += list.contacts.mr_z[q];
      }
      if (jl[q] - lo < hi - lo)
        add_to_j(load, rad, list, q, rolling);
    }
    if (!add_i)
      continue;
    GrainLoad &li = load[i];
    const double mri = -rad[i];
    for (int a = 0; a < 3; ++a) {
      li.f[a] += f[a];
      li.t[a] += mri * c[a];
    }
    if (rolling)
      for (int a = 0; a < 3; ++a)
        li.t[a] += m[a];
  }
}

// The j side of the deferred pairs, in list order, from the forces the pass left in the list.
inline void add_deferred_pairs(GrainLoad *load, const double *rad, const PairList &list,
                               bool rolling) {
  for (const std::uint32_t q : list.schedule.deferred)
    add_to_j(load, rad, list, q, rolling);
}

// The pass: the blocks of the list's schedule on the threads (BlockedPass, blocked_pass.hpp),
// each piece of pairs through `piece`, then the deferred pairs in order; the totals stay in
// `load`.
template <class Piece, class OwnRows>
[[gnu::always_inline]] inline std::int64_t
blocked_pair_pass(Particles &p, const PairList &list, std::vector<GrainLoad> &load,
                  const BlockHooks &hooks, bool rolling, Piece &&piece, OwnRows &&own_rows) {
  load.resize(p.size());
  BlockedPass<Piece, OwnRows> pass(list, hooks, piece, own_rows);
  const std::int64_t contacts = pass.run();
  add_deferred_pairs(load.data(), p.radius.data(), list, rolling);
  pass.finish_deferred_blocks();
  return contacts;
}

// The baseline pass: compute_pair_forces and add_pair_forces piece by piece.
template <class Coef>
[[gnu::always_inline]] inline std::int64_t
pair_forces_baseline(Particles &p, PairList &list, const Coef &c, double dt,
                     std::vector<GrainLoad> &load, const BlockHooks &hooks) {
  // compute_pair_forces leaves every force in the list: own_rows reads them there.
  const bool rolling = c.rolling;
  return blocked_pair_pass(
      p, list, load, hooks, rolling,
      [&](const PairPiece &pc) {
        const std::int64_t touching = compute_pair_forces(p, list, c, dt, pc.q0, pc.q1);
        add_pair_forces(load.data(), p.radius.data(), list, pc.q0, pc.q1, pc.lo, pc.hi, rolling,
                        pc.add_i);
        return touching;
      },
      [&](const PairPiece &pc) {
        add_pair_forces(load.data(), p.radius.data(), list, pc.q0, pc.q1, pc.lo, pc.hi, rolling);
      });
}

// The AVX-512 build (pair_forces.cpp calls it when the CPU has AVX-512): pairs [q0, q1) into
// the list, the same bits as compute_pair_forces; and the whole pass, the same bits as
// pair_forces_baseline.
std::int64_t pair_range_avx512(const Particles &p, PairList &list, const UniformCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1);
std::int64_t pair_range_avx512(const Particles &p, PairList &list, const SpeciesCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1);
std::int64_t pair_range_avx512(const Particles &p, PairList &list, const PairwiseCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1);
std::int64_t pair_forces_avx512(Particles &p, PairList &list, const UniformCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks);
std::int64_t pair_forces_avx512(Particles &p, PairList &list, const SpeciesCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks);
std::int64_t pair_forces_avx512(Particles &p, PairList &list, const PairwiseCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks);

} // namespace granlift::detail
