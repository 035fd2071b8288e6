#pragma once
// Half Verlet pair list in CSR form with a skin, and the per-pair state that lives with it:
// the tangential history (carried across rebuilds by rows, or by id pairs when the particle
// set changes) and the per-pair force written by the force pass when it is kept.
#include <cstdint>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/neighbor/cell_list.hpp"

namespace granlift {

// Most segments of the pair pass (PairList::segments): more threads than this share nothing
// more of it.
inline constexpr std::size_t kMaxSegments = 16;

struct PairList {
  // Pairs of particle i are offset[i] .. offset[i+1]-1; each pair appears once (i first).
  std::vector<std::uint32_t> offset;
  std::vector<std::uint32_t> i, j;  // members of each pair (i is also the CSR row)
  // Periodic image of j as seen from i: separation = x_i - x_j + shift_x[code] (and y).
  std::vector<std::uint8_t> image;
  double shift_x[9] = {}, shift_y[9] = {};

  // Blocks of rows for the parallel pair pass, derived from i and j by make_blocks: the pairs
  // of rows [blocks[k], blocks[k+1]) name only grains of rows [blocks[k], blocks[k+2]), so
  // blocks two apart never write the same grain; the few pairs whose j falls outside
  // (across the periodic boundary of the slowest axis) are listed in `deferred` (ascending):
  // the pass adds them to j after the blocks, in that order. blocks.front() = 0, back() = rows.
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
  // last blocks of two segments never write the same grain. Derived from the block count alone
  // (not the thread count).
  std::vector<std::uint32_t> segments;

  // Tangential spring of each pair: displacement of i relative to j [m].
  std::vector<double> hx, hy, hz;
  // Force pass output: force on i, and n x Ft (each grain's torque is -r times it).
  std::vector<double> fx, fy, fz, cx, cy, cz;

  std::size_t size() const { return j.size(); }

  // Build the list of all pairs closer than r_i + r_j + skin. Positions must lie in the box
  // in x and y. Every pair's history starts at zero.
  void build(const Box &box, const CellGrid &grid, const CellList &cells, const double *x,
             const double *y, const double *z, const double *radius, std::size_t n,
             double skin);
  // Derive `blocks`, `segments`, the deferred pairs and reads_deferred_j from offset, i and j
  // (build does it; call it after filling those by hand).
  // Fewest rows a block gets when the pairs allow it: small enough to balance two threads over
  // a thin bed, large enough that a block is more than its overhead.
  void make_blocks(std::size_t min_rows = 128);
};

// Contact history keyed by global ids, independent of array order: (min id, max id) -> the
// spring of the min-id grain relative to the max-id grain. Used to carry history across a
// change of the particle set (grains added, removed or edited); the step's own rebuilds carry
// it by rows (RowSprings), and a checkpoint stores the list itself.
struct HistoryEntry {
  std::uint64_t key;
  double sx, sy, sz;
};

std::uint64_t pair_key(std::int64_t a, std::int64_t b);
// Non-zero springs of `list`, sorted by key.
std::vector<HistoryEntry> save_history(const PairList &list, const std::int64_t *id);
// Set each pair's spring from `saved` (sorted by key); pairs not found keep zero.
void restore_history(PairList &list, const std::int64_t *id,
                     const std::vector<HistoryEntry> &saved);

// The non-zero springs of a list by rows, for a rebuild that keeps the same grains and only
// reorders them (the step's own rebuilds): restoring them needs no search by id keys, only a
// scan of each grain's few springs, and gives the same springs as save/restore_history.
struct RowSprings {
  std::vector<std::uint32_t> row, partner;  // the pair's rows in the old order
  std::vector<double> sx, sy, sz;           // spring of row relative to partner
};
RowSprings save_row_springs(const PairList &list);
// Set each pair's spring from `saved`, whose old row r is now row new_row[r]; pairs not found
// keep zero.
void restore_row_springs(PairList &list, const RowSprings &saved, const std::uint32_t *new_row);

} // namespace granlift
