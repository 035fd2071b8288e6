#include "granlift/neighbor/contact_history.hpp"

#include <algorithm>

namespace granlift {

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  const auto lo = std::uint64_t(std::min(a, b)), hi = std::uint64_t(std::max(a, b));
  return (lo << 32) | (hi & 0xffffffffu);
}

std::pair<std::int64_t, std::int64_t> ids_of_key(std::uint64_t key) {
  return {std::int64_t(key >> 32), std::int64_t(key & 0xffffffffu)};
}

std::vector<HistoryEntry> save_history(const PairList &list, const std::int64_t *id) {
  std::vector<HistoryEntry> out;
  const std::size_t n = list.topo.rows();
  // Counted first: growing `out` by doubling would hold two copies at its peak.
  std::size_t springs = 0;
  for (std::size_t p = 0; p < list.size(); ++p)
    springs += list.contacts.has_spring(p) ? 1 : 0;
  out.reserve(springs);
  const auto from = spring_arrays(list.contacts);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.topo.offset[i]; p < list.topo.offset[i + 1]; ++p) {
      if (!list.contacts.has_spring(p))
        continue;
      const std::int64_t a = id[i], b = id[list.topo.j[p]];
      HistoryEntry e{pair_key(a, b), {}};
      for (int v = 0; v < kSpringValues; ++v)
        e.s[v] = (a < b ? 1.0 : kSpringSign[v]) * from[v][p];
      out.push_back(e);
    }
  std::sort(out.begin(), out.end(),
            [](const HistoryEntry &l, const HistoryEntry &r) { return l.key < r.key; });
  return out;
}

void restore_history(PairList &list, const std::int64_t *id,
                     const std::vector<HistoryEntry> &saved) {
  if (saved.empty())
    return;
  const std::size_t n = list.topo.rows();
  const auto to = spring_arrays(list.contacts);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.topo.offset[i]; p < list.topo.offset[i + 1]; ++p) {
      const std::int64_t a = id[i], b = id[list.topo.j[p]];
      const std::uint64_t key = pair_key(a, b);
      auto it = std::lower_bound(saved.begin(), saved.end(), key,
                                 [](const HistoryEntry &e, std::uint64_t k) { return e.key < k; });
      if (it == saved.end() || it->key != key)
        continue;
      for (int v = 0; v < kSpringValues; ++v)
        to[v][p] = (a < b ? 1.0 : kSpringSign[v]) * it->s[v];
    }
}

RowSprings save_row_springs(const PairList &list) {
  RowSprings out;
  const std::size_t n = list.topo.rows();
  // Counted per chunk of rows, then each chunk fills its own span (the list's order).
  constexpr std::size_t kChunkRows = 1024;
  const std::size_t chunks = (n + kChunkRows - 1) / kChunkRows;
  std::vector<std::size_t> at(chunks + 1, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = row_chunk(c, kChunkRows, n);
    std::size_t k = 0;
    for (std::size_t p = list.topo.offset[r0]; p < list.topo.offset[r1]; ++p)
      k += list.contacts.has_spring(p) ? 1 : 0;
    at[c + 1] = k;
  }
  for (std::size_t c = 0; c < chunks; ++c)
    at[c + 1] += at[c];
  for (auto *a : {&out.row, &out.partner})
    a->resize(at[chunks]);
  out.s.resize(at[chunks] * kSpringValues);
  const auto from = spring_arrays(list.contacts);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = row_chunk(c, kChunkRows, n);
    std::size_t k = at[c];
    for (std::size_t p = list.topo.offset[r0]; p < list.topo.offset[r1]; ++p) {
      if (!list.contacts.has_spring(p))
        continue;
      out.row[k] = list.topo.i[p];
      out.partner[k] = list.topo.j[p];
      for (int v = 0; v < kSpringValues; ++v)
        out.s[k * kSpringValues + v] = from[v][p];
      ++k;
    }
  }
  return out;
}

void restore_row_springs(PairList &list, const RowSprings &saved, const std::uint32_t *new_row) {
  const std::size_t n = list.topo.rows(), m = saved.row.size();
  if (m == 0)
    return;
  // Each saved spring goes to the bucket of its lower new row (in the saved order), as its
  // index and its higher new row: 8 bytes a spring beside the saved ones, not a copy.
  std::vector<std::uint32_t> start(n + 1, 0), entry(m), higher(m);
  for (std::size_t e = 0; e < m; ++e)
    ++start[std::min(new_row[saved.row[e]], new_row[saved.partner[e]]) + 1];
  for (std::size_t r = 0; r < n; ++r)
    start[r + 1] += start[r];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t e = 0; e < m; ++e) {
      const std::uint32_t a = new_row[saved.row[e]], b = new_row[saved.partner[e]];
      const std::uint32_t k = fill[std::min(a, b)]++;
      entry[k] = std::uint32_t(e);
      higher[k] = std::max(a, b);
    }
  }
  const auto to = spring_arrays(list.contacts);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.topo.offset[i]; p < list.topo.offset[i + 1]; ++p) {
      const std::uint32_t j = list.topo.j[p], lo = std::min(std::uint32_t(i), j),
                          hi = std::max(std::uint32_t(i), j);
      for (std::uint32_t k = start[lo]; k < start[lo + 1]; ++k)
        if (higher[k] == hi) {
          // The saved springs are its row's as i: the same for this pair if that row is now
          // i, else seen from j (kSpringSign: a sign change, exact).
          const std::uint32_t e = entry[k];
          const bool same = new_row[saved.row[e]] == i;
          for (int v = 0; v < kSpringValues; ++v)
            to[v][p] = (same ? 1.0 : kSpringSign[v]) * saved.s[e * kSpringValues + v];
          break;
        }
    }
}

} // namespace granlift
