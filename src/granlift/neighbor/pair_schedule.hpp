#pragma once
// How the pair pass shares a pair list out to the threads without two of them writing one
// grain and without atomics (ARCHITECTURE.md "Determinism"): blocks of rows, the pairs deferred
// across the periodic boundary, and runs of blocks for the threads. Derived from the list's
// topology alone, never from the thread count, so the summation order is the state's.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "granlift/neighbor/pair_topology.hpp"

namespace granlift {

// Most segments of the pair pass (PairSchedule::segments): more threads than this share nothing
// more of it. The results do not depend on the number of segments (each grain sums its pairs in
// list order: forces/blocked_pass.hpp).
inline constexpr std::size_t kMaxSegments = 16;

struct PairSchedule {
  // Blocks of rows: the pairs of rows [blocks[k], blocks[k+1]) name only grains of rows
  // [blocks[k], blocks[k+2]), so blocks two apart never write the same grain; the few pairs
  // whose j falls outside (across the periodic boundary of the slowest axis) are listed in
  // `deferred` (ascending): the pass adds them to j after the blocks, in that order.
  // blocks.front() = 0, back() = rows.
  std::vector<std::uint32_t> blocks, deferred;
  // The blocks holding the j of a deferred pair, ascending: thread 0 starts them before its
  // other work in the pass (blocks of other segments read their grains; those wait for it) and
  // they are finished again at the end.
  std::vector<std::uint32_t> deferred_blocks;
  // Per block, whether one of its pairs has a member in deferred_blocks: the pass runs such a
  // block only once those have been started.
  std::vector<std::uint8_t> reads_deferred_j;
  // Runs of consecutive blocks for the threads: segment s is blocks [segments[s],
  // segments[s+1]), at least two of them (when there are two segments or more), so that the
  // last blocks of two segments never write the same grain. As many as the threads (a segment's
  // first block costs a second pass over its adds), within the block count.
  std::vector<std::uint32_t> segments;

  std::size_t block_count() const { return blocks.empty() ? 0 : blocks.size() - 1; }
};

// The schedule of a list. min_rows: fewest rows a block gets when the pairs allow it: small
// enough to balance two threads over a thin bed, large enough that a block is more than its
// overhead. segments: how many at the most (0: one per OpenMP thread).
PairSchedule make_schedule(const PairTopology &topo, std::size_t min_rows = 128,
                           std::size_t segments = 0);

} // namespace granlift
