#pragma once
// The blocked pass over the pair list's schedule (ARCHITECTURE.md "Determinism"), for
// pair_forces_kernel.hpp: which thread runs which block when, so that each grain receives its
// pair forces in an order fixed by the list alone. Include only from pair_forces_kernel.hpp.
//
// Block k of the list names only grains of rows [blocks[k], blocks[k+2]). The segments (runs
// of at least two blocks) are shared out to the threads in contiguous runs, and a thread done
// with its own run takes what is left of another's from the back. A segment runs its blocks in
// order but the last; its last block (which also writes the first rows of the next segment)
// runs once the next segment's first block has: right after it when the same thread runs both
// segments, else once the thread running the next one says so (a flag per segment; no two last
// blocks touch the same grain). Each grain so receives its pair forces in list order, as one
// thread running the blocks in order would add them: a segment's first block adds only to the
// next block's rows when it runs and leaves its pairs' forces in the list; its own rows get
// them (`own_rows`) right after the previous block, in run_last. The same bits for any thread
// count and any number of segments, and each block's rows are reached again by the next block
// to run while they are in cache.
//
// Hooks: `start` runs for each block before any pair reaches its rows (for the blocks holding
// a deferred pair's j, by thread 0 before anything else: a block of another segment reads
// them), `finish` (if set) once all its pairs are in (a block holding the j of a deferred pair
// is finished once more after the deferred pairs: its last finish sees its final loads).
#include <algorithm>
#include <array>
#include <atomic>
#include <thread>
#include <utility>

#include <omp.h>

#include "granlift/forces/contact_forces.hpp"

namespace granlift::detail {

// Pairs per piece of a block: computed into the pair list, then added to the grains while the
// piece is still in L1 (9 arrays x 256 x 8 B = 18 KB). A multiple of 8 (the AVX-512 width).
inline constexpr std::size_t kPairPiece = 256;

// A piece of a block: pairs [q0, q1), to be added to grain j where j lies in [lo, hi), and to
// grain i unless !add_i (a segment's first block: its pairs' forces are kept for own_rows, as
// the piece chooses: in the list or in a buffer of the segment's `slot`, for the block's pairs
// [block_q0, block_q1)).
struct PairPiece {
  std::size_t q0, q1;
  std::uint32_t lo, hi;
  bool add_i;
  std::size_t slot, block_q0, block_q1;
  std::uint32_t dlo, dhi; // the block's window: a pair whose j lies outside it is deferred
};

// `piece(PairPiece)` computes the pairs into the list, adds them to the loads as the piece says
// (the list must hold the forces of the pairs whose j it leaves out) and returns how many
// touch. `own_rows(PairPiece)` adds the pairs of a piece that `piece` ran without add_i, from
// the forces it kept, to i and to j where j lies in [lo, hi), as `piece` would have.
template <class Piece, class OwnRows> class BlockedPass {
public:
  [[gnu::always_inline]] BlockedPass(const PairList &list, const BlockHooks &hooks, Piece &piece,
                                     OwnRows &own_rows)
      : topo_(list.topo), s_(list.schedule), hooks_(hooks), piece_(piece), own_rows_(own_rows),
        nb_(s_.block_count()), ns_(s_.segments.empty() ? 0 : s_.segments.size() - 1),
        nt_(std::size_t(std::max(1, omp_get_max_threads()))),
        early_started_(s_.deferred_blocks.empty()) {
    for (std::size_t t = 0; t < nt_; ++t)
      if (const auto [sa, sb] = run_of(t); sa < sb)
        todo_[sa].store((std::uint64_t(sa) << 32) | sb, std::memory_order_relaxed);
  }

  // All blocks, on the threads; returns how many pairs touch.
  [[gnu::always_inline]] std::int64_t run() {
    std::int64_t contacts = 0;
#pragma omp parallel num_threads(int(nt_)) reduction(+ : contacts)
    contacts += Runner(*this).run(std::size_t(omp_get_thread_num()));
    return contacts;
  }

  // The blocks holding a deferred pair's j, finished again once the deferred pairs are in.
  [[gnu::always_inline]] void finish_deferred_blocks() {
    for (const std::uint32_t b : s_.deferred_blocks)
      finish_block(b);
  }

private:
  class Runner;

  // The blocks holding a deferred pair's j are read by a block of another segment (across the
  // periodic boundary of the slowest axis, or any pair reaching out of its window) at no fixed
  // time: thread 0 starts them first thing, the others are started when the pass reaches them.
  // A block that reads their rows (schedule.reads_deferred_j) waits until they are.
  [[gnu::always_inline]] bool early(std::size_t b) const {
    return std::binary_search(s_.deferred_blocks.begin(), s_.deferred_blocks.end(),
                              std::uint32_t(b));
  }
  [[gnu::always_inline]] void start_deferred_blocks() {
    if (s_.deferred_blocks.empty())
      return;
    for (const std::uint32_t b : s_.deferred_blocks)
      hooks_.start(s_.blocks[b], s_.blocks[b + 1], b);
    early_started_.store(true, std::memory_order_release);
  }
  [[gnu::always_inline]] void start_block(std::size_t b) {
    if (!early(b))
      hooks_.start(s_.blocks[b], s_.blocks[b + 1], b);
  }
  [[gnu::always_inline]] void finish_block(std::size_t b) {
    if (hooks_.finish)
      hooks_.finish(s_.blocks[b], s_.blocks[b + 1], b);
  }

  // Block k's pairs, piece by piece, with j inside the window of blocks k and k+1; with
  // `own_later` (a segment's first block but block 0) only to the rows of block k+1.
  [[gnu::always_inline]] std::int64_t run_block(std::size_t k, bool own_later) {
    std::int64_t touching = 0;
    if (s_.reads_deferred_j[k])
      while (!early_started_.load(std::memory_order_acquire))
        std::this_thread::yield();
    const std::size_t end = topo_.offset[s_.blocks[k + 1]];
    const std::size_t begin = topo_.offset[s_.blocks[k]];
    const std::uint32_t lo = s_.blocks[own_later ? k + 1 : k], hi = s_.blocks[std::min(k + 2, nb_)];
    for_each_piece(begin, end, [&](std::size_t q0, std::size_t q1) {
      touching += piece_(PairPiece{q0, q1, lo, hi, !own_later, own_later ? slot_of(k) : 0, begin,
                                   end, s_.blocks[k], hi});
    });
    return touching;
  }

  // Segment s's last block, once the next segment's first block has run; then that first
  // block's pairs to its own rows (after this block's, as in list order).
  [[gnu::always_inline]] std::int64_t run_last(std::size_t s) {
    const std::size_t k0 = s_.segments[s], k1 = s_.segments[s + 1];
    if (k0 == k1)
      return 0;
    const std::int64_t touching = run_block(k1 - 1, false);
    if (k1 - 1 > k0 || k0 == 0) // a later segment's first block is finished by the one before
      finish_block(k1 - 1);
    if (k1 < nb_) {
      // Piece by piece, as the block ran.
      const std::size_t begin = topo_.offset[s_.blocks[k1]], end = topo_.offset[s_.blocks[k1 + 1]];
      for_each_piece(begin, end, [&](std::size_t q0, std::size_t q1) {
        own_rows_(PairPiece{q0, q1, s_.blocks[k1], s_.blocks[k1 + 1], true, s + 1, begin, end, 0,
                            std::uint32_t(-1)});
      });
      finish_block(k1);
    }
    return touching;
  }

  // The end of the piece of a block's pairs [q0, end) that starts at q0: as many whole rows as
  // fit in kPairPiece pairs, a row longer than that alone and cut every kPairPiece pairs from
  // its start. A row's grain gets its row's pairs as one partial sum per piece, so how a row is
  // cut must depend on the row alone, not on where its block starts: then each grain's sum is
  // the same on any part of a decomposed box (docs/mpi.md) as in the whole.
  [[gnu::always_inline]] std::size_t piece_end(std::size_t q0, std::size_t end) const {
    const std::size_t limit = q0 + kPairPiece;
    if (limit >= end)
      return end;
    const std::size_t row_start = topo_.offset[topo_.i[limit]];
    return row_start > q0 ? row_start : limit;
  }
  // f(q0, q1) for each piece of a block's pairs [begin, end), in order.
  template <class F>
  [[gnu::always_inline]] void for_each_piece(std::size_t begin, std::size_t end, F &&f) const {
    for (std::size_t q0 = begin, q1; q0 < end; q0 = q1) {
      q1 = piece_end(q0, end);
      f(q0, q1);
    }
  }

  // The segment whose first block is k (0 for any other block).
  [[gnu::always_inline]] std::size_t slot_of(std::size_t k) const {
    const auto it = std::lower_bound(s_.segments.begin(), s_.segments.end(), std::uint32_t(k));
    return it != s_.segments.end() && *it == k ? std::size_t(it - s_.segments.begin()) : 0;
  }

  // Thread t owns the run of segments [t ns / nt, (t + 1) ns / nt) (about the grains it owns in
  // the static loops over grains, the kicks, so that loads stay in its cache).
  [[gnu::always_inline]] std::pair<std::size_t, std::size_t> run_of(std::size_t t) const {
    return {t * ns_ / nt_, (t + 1) * ns_ / nt_};
  }

  // A segment of the run starting at `first`, from its front or back, or ns if none is left.
  [[gnu::always_inline]] std::size_t take(std::size_t first, bool front) {
    std::atomic<std::uint64_t> &w = todo_[first];
    std::uint64_t v = w.load(std::memory_order_relaxed);
    for (;;) {
      const std::uint64_t next = v >> 32, end = v & 0xffffffffu;
      if (next >= end)
        return ns_;
      const std::uint64_t taken = front ? ((next + 1) << 32) | end : (next << 32) | (end - 1);
      if (w.compare_exchange_weak(v, taken, std::memory_order_relaxed))
        return front ? next : end - 1;
    }
  }

  const PairTopology &topo_;
  const PairSchedule &s_;
  const BlockHooks &hooks_;
  Piece &piece_;
  OwnRows &own_rows_;
  const std::size_t nb_, ns_, nt_;
  std::atomic<bool> early_started_;
  // Whether each segment's first block has run (its runner sets it; the runner of the previous
  // segment waits for it before that segment's last block).
  std::array<std::atomic<bool>, kMaxSegments> first_ran_{};
  // The segments not yet taken: run r is kept at todo[its first segment] as
  // (next << 32) | end, changed by CAS.
  std::array<std::atomic<std::uint64_t>, kMaxSegments> todo_{};
};

// One thread's part of the pass.
template <class Piece, class OwnRows> class BlockedPass<Piece, OwnRows>::Runner {
public:
  [[gnu::always_inline]] explicit Runner(BlockedPass &pass) : pass_(pass) {}

  // Thread t's own run from the front, then the others' runs from the back, the nearest
  // thread's first; returns how many of the pairs it ran touch.
  [[gnu::always_inline]] std::int64_t run(std::size_t t) {
    if (t == 0)
      pass_.start_deferred_blocks();
    take_all(pass_.run_of(t), true);
    for (std::size_t d = 1; d < pass_.nt_; ++d)
      take_all(pass_.run_of((t + d) % pass_.nt_), false);
    // The last block of the last segment this thread ran writes the first rows of the next
    // segment: it runs once that segment's first block has (seldom a wait).
    run_pending();
    return contacts_;
  }

private:
  [[gnu::always_inline]] void take_all(std::pair<std::size_t, std::size_t> run, bool front) {
    if (run.first < run.second)
      for (std::size_t s = pass_.take(run.first, front); s < pass_.ns_;
           s = pass_.take(run.first, front))
        run_segment(s);
  }

  // The last block of the segment this thread ran before, once the next segment's first block
  // has run.
  [[gnu::always_inline]] void run_pending() {
    if (pending_ == pass_.ns_)
      return;
    if (pending_ + 1 < pass_.ns_)
      while (!pass_.first_ran_[pending_ + 1].load(std::memory_order_acquire))
        std::this_thread::yield();
    contacts_ += pass_.run_last(pending_);
    pending_ = pass_.ns_;
  }

  // Segment s, all but its last block, which is left pending. Its first block runs before any
  // wait (the earlier pending block waits until then): no thread ever waits while a segment it
  // has taken has not run its first block, so the waits cannot close a cycle.
  [[gnu::always_inline]] void run_segment(std::size_t s) {
    const std::size_t k0 = pass_.s_.segments[s], k1 = pass_.s_.segments[s + 1];
    if (k0 < k1)
      pass_.start_block(k0);
    for (std::size_t k = k0; k + 1 < k1; ++k) {
      pass_.start_block(k + 1);
      contacts_ += pass_.run_block(k, k == k0 && k0 > 0);
      if (k == k0)
        pass_.first_ran_[s].store(true, std::memory_order_release);
      // Block k has had its pairs and the block before's (a segment's first block gets the
      // previous segment's last block in run_last; block 0 has none before it).
      if (k > k0 || k == 0)
        pass_.finish_block(k);
      // The segment this thread ran before: its last block runs now (when it is the previous
      // segment, right away, while the rows it shares with this first block are in cache).
      if (k == k0)
        run_pending();
    }
    if (k1 - k0 < 2) // a lone block is its segment's last (only when there is one segment)
      pass_.first_ran_[s].store(true, std::memory_order_release);
    run_pending();
    pending_ = s;
  }

  BlockedPass &pass_;
  std::size_t pending_ = pass_.ns_; // the segment whose last block waits (ns: none)
  std::int64_t contacts_ = 0;
};

} // namespace granlift::detail
