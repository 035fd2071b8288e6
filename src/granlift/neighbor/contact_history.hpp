#pragma once
// Carrying the tangential springs of a pair list across a rebuild. The step's own rebuilds keep
// the same grains and only reorder them: RowSprings carries the springs by rows. A change of
// the particle set (grains added, removed or edited) carries them by global ids: HistoryEntry.
// A checkpoint stores the list itself.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "granlift/neighbor/pair_list.hpp"

namespace granlift {

// A pair's history, the springs of ContactState: the tangential one (i relative to j: its sign
// changes with the grain taken as i) then the rolling one (the same from either grain).
inline constexpr int kSpringValues = 6;
inline constexpr int kTangentialSpring = 0, kRollingSpring = 3; // where each begins
inline constexpr double kSpringSign[kSpringValues] = {-1, -1, -1, 1, 1, 1}; // seen from j
// The springs' arrays of a ContactState (const or not), in that order.
template <class C> auto spring_arrays(C &c) {
  return std::array{c.hx.data(), c.hy.data(), c.hz.data(), c.ux.data(), c.uy.data(), c.uz.data()};
}

// Contact history keyed by global ids, independent of array order: (min id, max id) -> the
// springs as the min-id grain sees them (that grain as i).
struct HistoryEntry {
  std::uint64_t key;
  double s[kSpringValues];
};

std::uint64_t pair_key(std::int64_t a, std::int64_t b);
// The two ids of a key (the smaller first): pair_key's inverse.
std::pair<std::int64_t, std::int64_t> ids_of_key(std::uint64_t key);
// Non-zero springs of `list`, sorted by key.
std::vector<HistoryEntry> save_history(const PairList &list, const std::int64_t *id);
// Set each pair's spring from `saved` (sorted by key); pairs not found keep zero.
void restore_history(PairList &list, const std::int64_t *id,
                     const std::vector<HistoryEntry> &saved);

// The non-zero springs of a list by rows, for a rebuild that keeps the same grains and only
// reorders them: restoring them needs no search by id keys, only a scan of each grain's few
// springs, and gives the same springs as save/restore_history.
struct RowSprings {
  std::vector<std::uint32_t> row, partner; // the pair's rows in the old order
  std::vector<double> s;                   // kSpringValues a pair: row's springs (row as i)
};
RowSprings save_row_springs(const PairList &list);
// Set each pair's spring from `saved`, whose old row r is now row new_row[r]; pairs not found
// keep zero.
void restore_row_springs(PairList &list, const RowSprings &saved, const std::uint32_t *new_row);

} // namespace granlift
