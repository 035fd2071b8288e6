#pragma once
// The pair pass, instantiated once per instruction set (pair_forces.cpp for the baseline,
// pair_forces_avx512.cpp compiled for x86-64-v4). Include only from those files and tests.
#include <algorithm>
#include <array>
#include <atomic>
#include <thread>

#include <omp.h>

#include "granlift/forces/contact_forces.hpp"

namespace granlift::detail {

// Pairs per piece of a block: computed into the pair list, then added to the grains while the
// piece is still in L1 (9 arrays x 256 x 8 B = 18 KB). A multiple of 8 (the AVX-512 width).
inline constexpr std::size_t kPairPiece = 256;

// Pair q's force and torque on its grain j: f_j -= f, t_j += (-r_j) (n x Ft).
[[gnu::always_inline]] inline void add_to_j(GrainLoad *load, const double *rad,
                                            const PairList &list, std::size_t q) {
  GrainLoad &lj = load[list.topo.j[q]];
  const double mrj = -rad[list.topo.j[q]];
  lj.f[0] -= list.contacts.fx[q];
  lj.f[1] -= list.contacts.fy[q];
  lj.f[2] -= list.contacts.fz[q];
  lj.t[0] += mrj * list.contacts.nft_x[q];
  lj.t[1] += mrj * list.contacts.nft_y[q];
  lj.t[2] += mrj * list.contacts.nft_z[q];
}

// Add the per-pair forces of pairs [q0, q1) to both grains' loads: f_i += f, f_j -= f, and
// each grain the torque -r (n x Ft), written as (-r) (n x Ft) (the same bits). The pairs of
// one row are summed in registers and added to grain i once (a chain of stores and reloads of
// the same grain would serialise the loop). pair_forces_avx512.cpp does the same operations
// in the same order on whole cache lines. Grain j is left out where it lies outside the
// block's window [lo, hi) (a deferred pair: add_deferred_pairs adds it).
[[gnu::always_inline]] inline void add_pair_forces(GrainLoad *load, const double *rad,
                                                   const PairList &list, std::size_t q0,
                                                   std::size_t q1, std::uint32_t lo,
                                                   std::uint32_t hi) {
  const double *pfx = list.contacts.fx.data(), *pfy = list.contacts.fy.data(),
               *pfz = list.contacts.fz.data();
  const double *pcx = list.contacts.nft_x.data(), *pcy = list.contacts.nft_y.data(),
               *pcz = list.contacts.nft_z.data();
  const std::uint32_t *jl = list.topo.j.data();
  std::size_t q = q0;
  while (q < q1) {
    const std::uint32_t i = list.topo.i[q];
    const std::size_t row_end = std::min<std::size_t>(q1, list.topo.offset[i + 1]);
    double f[3] = {0, 0, 0}, c[3] = {0, 0, 0};
    for (; q < row_end; ++q) {
      f[0] += pfx[q];
      f[1] += pfy[q];
      f[2] += pfz[q];
      c[0] += pcx[q];
      c[1] += pcy[q];
      c[2] += pcz[q];
      if (jl[q] - lo < hi - lo)
        add_to_j(load, rad, list, q);
    }
    GrainLoad &li = load[i];
    const double mri = -rad[i];
    for (int a = 0; a < 3; ++a) {
      li.f[a] += f[a];
      li.t[a] += mri * c[a];
    }
  }
}

// The j side of the deferred pairs, in list order, from the forces the pass left in the list.
inline void add_deferred_pairs(GrainLoad *load, const double *rad, const PairList &list) {
  for (const std::uint32_t q : list.schedule.deferred)
    add_to_j(load, rad, list, q);
}

// The blocked pass (ARCHITECTURE.md "Determinism"): block k of the list names only grains of
// rows [blocks[k], blocks[k+2]). The segments (runs of at least two blocks) are shared out to
// the threads in contiguous runs, and a thread done with its own run takes what is left of
// another's from the back. A segment runs its blocks in order but the last; its last block
// (which also writes the first rows of the next segment) runs once the next segment's first
// block has: right after it when the same thread runs both segments, else once the thread
// running the next one says so (a flag per segment; no two last blocks touch the same grain).
// Each grain so receives its pair forces in an order fixed by the list alone (a first block's
// rows get their own block's pairs, then the previous block's): the same bits for any thread
// count or schedule. Each block's rows are reached again by the next block to run while they
// are in cache. `hooks.start` runs for each block before any pair reaches its rows (for the
// blocks holding a deferred pair's j, by thread 0 before anything else: a block of another
// segment reads them), `hooks.finish` (if set) once all its pairs are in (a block holding the j
// of a deferred pair is finished once more after the deferred pairs: its last finish sees its
// final loads).
// `piece(q0, q1, lo, hi)` computes pairs [q0, q1) into the list, adds them to the loads (j only
// inside the window [lo, hi); the list must then hold the forces of the others) and returns how
// many touch. Then the deferred pairs, in order; the totals stay in `load`.
template <class Piece>
[[gnu::always_inline]] inline std::int64_t
blocked_pair_pass(Particles &p, const PairList &list, std::vector<GrainLoad> &load,
                  const BlockHooks &hooks, Piece &&piece) {
  const std::size_t nb = list.schedule.blocks.empty() ? 0 : list.schedule.blocks.size() - 1;
  const std::size_t ns = list.schedule.segments.empty() ? 0 : list.schedule.segments.size() - 1;
  load.resize(p.size());
  // The blocks holding a deferred pair's j are read by a block of another segment (across the
  // periodic boundary of the slowest axis, or any pair reaching out of its window) at no fixed
  // time: thread 0 starts them first thing in the threads, the others are started when the
  // pass reaches them. A block that reads their rows (list.schedule.reads_deferred_j) waits until
  // they are.
  const auto early = [&](std::size_t b) {
    return std::binary_search(list.schedule.deferred_blocks.begin(),
                              list.schedule.deferred_blocks.end(), std::uint32_t(b));
  };
  std::atomic<bool> early_started{list.schedule.deferred_blocks.empty()};
  const auto run_block = [&](std::size_t k) {
    std::int64_t touching = 0;
    if (list.schedule.reads_deferred_j[k])
      while (!early_started.load(std::memory_order_acquire))
        std::this_thread::yield();
    const std::size_t end = list.topo.offset[list.schedule.blocks[k + 1]];
    const std::uint32_t lo = list.schedule.blocks[k],
                        hi = list.schedule.blocks[std::min(k + 2, nb)];
    for (std::size_t q0 = list.topo.offset[list.schedule.blocks[k]]; q0 < end; q0 += kPairPiece)
      touching += piece(q0, std::min(end, q0 + kPairPiece), lo, hi);
    return touching;
  };
  const auto start_block = [&](std::size_t b) {
    if (!early(b))
      hooks.start(list.schedule.blocks[b], list.schedule.blocks[b + 1], b);
  };
  const auto finish_block = [&](std::size_t b) {
    if (hooks.finish)
      hooks.finish(list.schedule.blocks[b], list.schedule.blocks[b + 1], b);
  };
  // Segment s's last block, once the next segment's first block has run.
  const auto run_last = [&](std::size_t s) -> std::int64_t {
    const std::size_t k0 = list.schedule.segments[s], k1 = list.schedule.segments[s + 1];
    if (k0 == k1)
      return 0;
    const std::int64_t touching = run_block(k1 - 1);
    if (k1 - 1 > k0 || k0 == 0) // a later segment's first block is finished by the one before
      finish_block(k1 - 1);
    if (k1 < nb)
      finish_block(k1);
    return touching;
  };
  // Whether each segment's first block has run (its runner sets it; the runner of the previous
  // segment waits for it before that segment's last block).
  std::array<std::atomic<bool>, kMaxSegments> first_ran{};
  // The segments not yet taken. Thread t owns the run [t ns / nt, (t + 1) ns / nt) (about the
  // grains it owns in the static loops over grains, the kicks, so that loads stay in its
  // cache) and takes it from the front; a thread done with its own takes another's from the
  // back. Run r is kept at todo[its first segment] as (next << 32) | end, changed by CAS.
  const std::size_t nt = std::size_t(std::max(1, omp_get_max_threads()));
  std::array<std::atomic<std::uint64_t>, kMaxSegments> todo{};
  const auto run_of = [&](std::size_t t) {
    return std::pair{t * ns / nt, (t + 1) * ns / nt};
  };
  for (std::size_t t = 0; t < nt; ++t)
    if (const auto [sa, sb] = run_of(t); sa < sb)
      todo[sa].store((std::uint64_t(sa) << 32) | sb, std::memory_order_relaxed);
  // Segment of run `first` from its front or back, or ns if none is left.
  const auto take = [&](std::size_t first, bool front) -> std::size_t {
    std::atomic<std::uint64_t> &w = todo[first];
    std::uint64_t v = w.load(std::memory_order_relaxed);
    for (;;) {
      const std::uint64_t next = v >> 32, end = v & 0xffffffffu;
      if (next >= end)
        return ns;
      const std::uint64_t taken = front ? ((next + 1) << 32) | end : (next << 32) | (end - 1);
      if (w.compare_exchange_weak(v, taken, std::memory_order_relaxed))
        return front ? next : end - 1;
    }
  };
  std::int64_t contacts = 0;
#pragma omp parallel num_threads(int(nt)) reduction(+ : contacts)
  {
    const std::size_t t = std::size_t(omp_get_thread_num());
    if (t == 0 && !list.schedule.deferred_blocks.empty()) {
      for (const std::uint32_t b : list.schedule.deferred_blocks)
        hooks.start(list.schedule.blocks[b], list.schedule.blocks[b + 1], b);
      early_started.store(true, std::memory_order_release);
    }
    // The segment whose last block waits for the next segment's first block (ns: none).
    std::size_t pending = ns;
    const auto run_pending = [&] {
      if (pending == ns)
        return;
      if (pending + 1 < ns)
        while (!first_ran[pending + 1].load(std::memory_order_acquire))
          std::this_thread::yield();
      contacts += run_last(pending);
      pending = ns;
    };
    // Segment s, all but its last block, which is left pending. Its first block runs before
    // any wait (the earlier pending block waits until then): no thread ever waits while a
    // segment it has taken has not run its first block, so the waits cannot close a cycle.
    const auto run_segment = [&](std::size_t s) {
      const std::size_t k0 = list.schedule.segments[s], k1 = list.schedule.segments[s + 1];
      if (k0 < k1)
        start_block(k0);
      for (std::size_t k = k0; k + 1 < k1; ++k) {
        start_block(k + 1);
        contacts += run_block(k);
        if (k == k0)
          first_ran[s].store(true, std::memory_order_release);
        // Block k has had its pairs and the block before's (a segment's first block gets the
        // previous segment's last block in run_last; block 0 has none before it).
        if (k > k0 || k == 0)
          finish_block(k);
        // The segment this thread ran before: its last block runs now (when it is the previous
        // segment, right away, while the rows it shares with this first block are in cache).
        if (k == k0)
          run_pending();
      }
      if (k1 - k0 < 2) // a lone block is its segment's last (only when there is one segment)
        first_ran[s].store(true, std::memory_order_release);
      run_pending();
      pending = s;
    };
    const auto [sa, sb] = run_of(t);
    if (sa < sb)
      for (std::size_t s = take(sa, true); s < ns; s = take(sa, true))
        run_segment(s);
    // Then the others' runs from the back, the nearest thread's first.
    for (std::size_t d = 1; d < nt; ++d) {
      const auto [first, end] = run_of((t + d) % nt);
      if (first < end)
        for (std::size_t s = take(first, false); s < ns; s = take(first, false))
          run_segment(s);
    }
    // The last block of the last segment this thread ran writes the first rows of the next
    // segment: it runs once that segment's first block has (seldom a wait).
    run_pending();
  }
  add_deferred_pairs(load.data(), p.radius.data(), list);
  // The blocks holding a deferred pair's j are finished again, now with everything in.
  for (const std::uint32_t b : list.schedule.deferred_blocks)
    finish_block(b);
  return contacts;
}

// The baseline pass: compute_pair_forces and add_pair_forces piece by piece.
template <class Coef>
[[gnu::always_inline]] inline std::int64_t
pair_forces_baseline(Particles &p, PairList &list, const Coef &c, double dt,
                     std::vector<GrainLoad> &load, const BlockHooks &hooks) {
  return blocked_pair_pass(p, list, load, hooks,
                           [&](std::size_t q0, std::size_t q1, std::uint32_t lo, std::uint32_t hi) {
                             const std::int64_t touching =
                                 compute_pair_forces(p, list, c, dt, q0, q1);
                             add_pair_forces(load.data(), p.radius.data(), list, q0, q1, lo, hi);
                             return touching;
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
