#include "granlift/neighbor/pair_schedule.hpp"

#include <algorithm>

#include <omp.h>

namespace granlift {

namespace {

// Pairs reaching across more than half the rows close the periodic box along the slowest axis
// of the cell order (the last slab meets the first): they do not shape the blocks and are
// deferred, like any pair that falls outside its block's window.
bool near(std::size_t rows, std::uint32_t r, std::uint32_t other) {
  return (r > other ? r - other : other - r) <= rows / 2;
}

// The block boundaries: blocks.front() = 0, back() = rows.
std::vector<std::uint32_t> make_blocks(const PairTopology &topo, std::size_t min_rows) {
  const std::vector<std::uint32_t> &offset = topo.offset, &i = topo.i, &j = topo.j;
  const std::size_t n = topo.rows();
  // low[s]: the lowest row named by the near pairs of rows s and after. A block may start at s
  // only if low[s] >= s: no later pair reaches back across the boundary.
  std::vector<std::uint32_t> low(n + 1, std::uint32_t(n));
  for (std::size_t r = n; r-- > 0;) {
    std::uint32_t m = std::uint32_t(r);
    for (std::uint32_t q = offset[r]; q < offset[r + 1]; ++q)
      if (near(n, std::uint32_t(r), j[q]))
        m = std::min(m, j[q]);
    low[r] = std::min(low[r + 1], m);
  }
  std::vector<std::uint32_t> blocks(1, 0);
  std::size_t start = 0, reach_prev = 0; // reach: one past the highest row a block names
  while (start < n) {
    // The block must reach past what the previous one writes (so that block k-1 writes only
    // rows below blocks[k+1]) and end where no later pair reaches back.
    std::size_t end = std::max(start + min_rows, reach_prev);
    while (end < n && low[end] < end)
      ++end;
    end = std::min(end, n);
    std::size_t reach = end;
    for (std::uint32_t q = offset[start]; q < offset[end]; ++q)
      if (near(n, i[q], j[q]))
        reach = std::max<std::size_t>(reach, j[q] + 1);
    blocks.push_back(std::uint32_t(end));
    reach_prev = reach;
    start = end;
  }
  return blocks;
}

// `most` segments at the most (and kMaxSegments), of at least two blocks each.
std::vector<std::uint32_t> make_segments(std::size_t nb, std::size_t most) {
  const std::size_t ns = std::max<std::size_t>(1, std::min({kMaxSegments, nb / 2, most}));
  std::vector<std::uint32_t> segments(1, 0);
  for (std::size_t s = 1; s <= ns; ++s)
    segments.push_back(std::uint32_t(s * nb / ns));
  return segments;
}

// The deferred pairs (j outside their block's window), the blocks holding their j, and which
// blocks read those blocks' rows.
void defer_pairs(const PairTopology &topo, PairSchedule &out) {
  const std::vector<std::uint32_t> &offset = topo.offset, &i = topo.i, &j = topo.j,
                                   &blocks = out.blocks;
  const std::size_t n = topo.rows(), nb = out.block_count();
  for (std::size_t k = 0; k < nb; ++k) {
    const std::uint32_t lo = blocks[k], hi = k + 2 < blocks.size() ? blocks[k + 2] : std::uint32_t(n);
    for (std::uint32_t q = offset[blocks[k]]; q < offset[blocks[k + 1]]; ++q)
      if (j[q] < lo || j[q] >= hi)
        out.deferred.push_back(q);
  }
  std::vector<std::uint32_t> &db = out.deferred_blocks;
  for (const std::uint32_t q : out.deferred)
    db.push_back(
        std::uint32_t(std::upper_bound(blocks.begin(), blocks.end(), j[q]) - blocks.begin() - 1));
  std::sort(db.begin(), db.end());
  db.erase(std::unique(db.begin(), db.end()), db.end());
  // A block reads the rows of deferred_blocks if one of its pairs has a member there.
  std::vector<std::uint8_t> deferred_row(n, 0);
  for (const std::uint32_t b : db)
    std::fill(deferred_row.begin() + blocks[b], deferred_row.begin() + blocks[b + 1], 1);
  out.reads_deferred_j.assign(nb, 0);
  for (std::size_t k = 0; k < nb; ++k)
    for (std::uint32_t q = offset[blocks[k]];
         q < offset[blocks[k + 1]] && !out.reads_deferred_j[k]; ++q)
      out.reads_deferred_j[k] = deferred_row[i[q]] | deferred_row[j[q]];
}

} // namespace

PairSchedule make_schedule(const PairTopology &topo, std::size_t min_rows, std::size_t segments) {
  PairSchedule out;
  out.blocks = make_blocks(topo, min_rows);
  out.segments = make_segments(out.block_count(),
                               segments ? segments : std::size_t(std::max(1, omp_get_max_threads())));
  defer_pairs(topo, out);
  return out;
}

} // namespace granlift
