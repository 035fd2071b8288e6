#include "granlift/neighbor/pair_list.hpp"

#include <algorithm>
#include <iterator>
#include <utility>

namespace granlift {

namespace {
// v resized to n for overwriting (its contents are not kept). Grown with 1/8 headroom, so that
// a list a little longer than the last one does not reallocate its arrays at every rebuild
// (each reallocation leaves the old arrays' pages to the allocator, which seldom returns them).
template <class V> void fit(V &v, std::size_t n) {
  if (n > v.capacity()) {
    V fresh;
    fresh.reserve(n + n / 8);
    v.swap(fresh);
  }
  v.resize(n);
}

// Whether pair p of `list` holds a spring (the saves keep only those).
bool has_spring(const PairList &list, std::size_t p) {
  return list.hx[p] != 0.0 || list.hy[p] != 0.0 || list.hz[p] != 0.0;
}

// Rows [c k, min(n, (c + 1) k)) of chunk c, for the loops that share rows out in chunks of k.
std::pair<std::size_t, std::size_t> chunk_rows(std::size_t c, std::size_t k, std::size_t n) {
  return {c * k, std::min(n, (c + 1) * k)};
}

// The cells of one cell's half stencil that exist (z is not periodic), with the periodic
// image under which each is seen; computed once for the consecutive grains of one cell.
struct StencilCells {
  std::uint32_t cell = ~0u;  // whose stencil this is
  int count = 0;
  std::uint32_t index[14];
  std::uint8_t code[14];
  double sx[14], sy[14];

  void set(std::uint32_t c, const Box &box, const CellGrid &g) {
    cell = c;
    count = 0;
    int own[3];
    g.coords(c, own);
    const double lx = box.length(0), ly = box.length(1);
    for (const auto &o : g.stencil) {
      const int nz = own[2] + o[2];
      if (nz < 0 || nz >= g.n[2])
        continue;
      int nx = own[0] + o[0], ny = own[1] + o[1];
      int kx = 0, ky = 0; // image of the neighbour cell: -1, 0, +1 box lengths
      if (nx < 0)
        nx += g.n[0], kx = -1;
      else if (nx >= g.n[0])
        nx -= g.n[0], kx = 1;
      if (ny < 0)
        ny += g.n[1], ky = -1;
      else if (ny >= g.n[1])
        ny -= g.n[1], ky = 1;
      const int at[3] = {nx, ny, nz};
      index[count] = g.index(at);
      code[count] = std::uint8_t((kx + 1) + 3 * (ky + 1));
      sx[count] = -kx * lx;
      sy[count] = -ky * ly;
      ++count;
    }
  }
};

template <class Visit>
void visit_neighbours(std::uint32_t i, const StencilCells &st, const CellList &cells,
                      const double *x, const double *y, const double *z, const double *radius,
                      double skin, Visit &&visit) {
  const double xi = x[i], yi = y[i], zi = z[i], ri = radius[i];
  for (int k = 0; k < st.count; ++k) {
    const std::uint32_t nc = st.index[k];
    const bool same = (nc == st.cell);
    const double sx = st.sx[k], sy = st.sy[k];
    for (std::uint32_t q = cells.start[nc]; q < cells.start[nc + 1]; ++q) {
      const std::uint32_t jj = cells.order[q];
      if (same && jj <= i)
        continue;
      const double dx = xi - x[jj] + sx, dy = yi - y[jj] + sy, dz = zi - z[jj];
      const double cut = ri + radius[jj] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        visit(jj, st.code[k]);
    }
  }
}
} // namespace

void PairList::build(const Box &box, const CellGrid &grid, const CellList &cells, const double *x,
                     const double *y, const double *z, const double *radius, std::size_t n,
                     double skin) {
  for (int kx = -1; kx <= 1; ++kx)
    for (int ky = -1; ky <= 1; ++ky) {
      shift_x[(kx + 1) + 3 * (ky + 1)] = -kx * box.length(0);
      shift_y[(kx + 1) + 3 * (ky + 1)] = -ky * box.length(1);
    }
  // One visit of each grain's neighbours: each chunk of rows lists its pairs on its own, then
  // the chunks are copied into place (the same pairs in the same order as row by row).
  constexpr std::size_t kChunkRows = 256;
  const std::size_t chunks = (n + kChunkRows - 1) / kChunkRows;
  std::vector<std::vector<std::uint32_t>> chunk_j(chunks);
  std::vector<std::vector<std::uint8_t>> chunk_image(chunks);
  // Room for a chunk's pairs: the last list's pairs per row and one more (a first list: 8).
  const std::size_t last_rows = offset.empty() ? 0 : offset.size() - 1;
  const std::size_t per_row = last_rows > 0 ? j.size() / last_rows + 1 : 8;
  const std::size_t reserve = per_row * kChunkRows;
  offset.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t c = 0; c < chunks; ++c) {
    // Filled here and moved out at the end: the chunks' vectors sit side by side, and two
    // threads growing neighbouring ones in place would share their cache lines.
    std::vector<std::uint32_t> cj;
    std::vector<std::uint8_t> ci;
    cj.reserve(reserve);
    ci.reserve(reserve);
    StencilCells st;
    const auto [r0, r1] = chunk_rows(c, kChunkRows, n);
    for (std::size_t i = r0; i < r1; ++i) {
      const std::size_t before = cj.size();
      if (cells.cell[i] != st.cell)
        st.set(cells.cell[i], box, grid);
      visit_neighbours(std::uint32_t(i), st, cells, x, y, z, radius, skin,
                       [&](std::uint32_t jj, std::uint8_t code) {
                         cj.push_back(jj);
                         ci.push_back(code);
                       });
      offset[i + 1] = std::uint32_t(cj.size() - before);
    }
    chunk_j[c] = std::move(cj);
    chunk_image[c] = std::move(ci);
  }
  for (std::size_t i = 0; i < n; ++i)
    offset[i + 1] += offset[i];
  const std::size_t np = offset[n];
  fit(this->i, np);
  fit(j, np);
  fit(image, np);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = chunk_rows(c, kChunkRows, n);
    std::copy(chunk_j[c].begin(), chunk_j[c].end(), j.begin() + offset[r0]);
    std::copy(chunk_image[c].begin(), chunk_image[c].end(), image.begin() + offset[r0]);
    for (std::size_t r = r0; r < r1; ++r)
      std::fill(this->i.begin() + offset[r], this->i.begin() + offset[r + 1], std::uint32_t(r));
  }
  std::vector<double> *const zeroed[] = {&hx, &hy, &hz, &fx, &fy, &fz, &cx, &cy, &cz};
  for (std::vector<double> *a : zeroed)
    fit(*a, np);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < std::size(zeroed); ++k)
    std::fill(zeroed[k]->begin(), zeroed[k]->end(), 0.0);
  make_blocks();
}

void PairList::make_blocks(std::size_t min_rows) {
  const std::size_t n = offset.empty() ? 0 : offset.size() - 1;
  // Pairs reaching across more than half the rows close the periodic box along the slowest
  // axis of the cell order (the last slab meets the first): they do not shape the blocks and
  // are deferred below, like any pair that falls outside its block's window.
  const auto near = [&](std::uint32_t r, std::uint32_t other) {
    return (r > other ? r - other : other - r) <= n / 2;
  };
  // low[s]: the lowest row named by the near pairs of rows s and after. A block may start at s
  // only if low[s] >= s: no later pair reaches back across the boundary.
  std::vector<std::uint32_t> low(n + 1, std::uint32_t(n));
  for (std::size_t r = n; r-- > 0;) {
    std::uint32_t m = std::uint32_t(r);
    for (std::uint32_t q = offset[r]; q < offset[r + 1]; ++q)
      if (near(std::uint32_t(r), j[q]))
        m = std::min(m, j[q]);
    low[r] = std::min(low[r + 1], m);
  }
  blocks.assign(1, 0);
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
      if (near(i[q], j[q]))
        reach = std::max<std::size_t>(reach, j[q] + 1);
    blocks.push_back(std::uint32_t(end));
    reach_prev = reach;
    start = end;
  }
  // At most kMaxSegments segments (what the threads can share), of at least two blocks each.
  const std::size_t nb = blocks.size() - 1;
  const std::size_t ns = std::max<std::size_t>(1, std::min(kMaxSegments, nb / 2));
  segments.assign(1, 0);
  for (std::size_t s = 1; s <= ns; ++s)
    segments.push_back(std::uint32_t(s * nb / ns));
  deferred.clear();
  for (std::size_t k = 0; k + 1 < blocks.size(); ++k) {
    const std::uint32_t lo = blocks[k],
                        hi = k + 2 < blocks.size() ? blocks[k + 2] : std::uint32_t(n);
    for (std::uint32_t q = offset[blocks[k]]; q < offset[blocks[k + 1]]; ++q)
      if (j[q] < lo || j[q] >= hi)
        deferred.push_back(q);
  }
  deferred_blocks.clear();
  for (const std::uint32_t q : deferred)
    deferred_blocks.push_back(
        std::uint32_t(std::upper_bound(blocks.begin(), blocks.end(), j[q]) - blocks.begin() - 1));
  std::sort(deferred_blocks.begin(), deferred_blocks.end());
  deferred_blocks.erase(std::unique(deferred_blocks.begin(), deferred_blocks.end()),
                        deferred_blocks.end());
  // A block reads the rows of deferred_blocks if one of its pairs has a member there.
  std::vector<std::uint8_t> deferred_row(n, 0);
  for (const std::uint32_t b : deferred_blocks)
    std::fill(deferred_row.begin() + blocks[b], deferred_row.begin() + blocks[b + 1], 1);
  reads_deferred_j.assign(nb, 0);
  for (std::size_t k = 0; k < nb; ++k)
    for (std::uint32_t q = offset[blocks[k]]; q < offset[blocks[k + 1]] && !reads_deferred_j[k];
         ++q)
      reads_deferred_j[k] = deferred_row[i[q]] | deferred_row[j[q]];
}

std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  const auto lo = std::uint64_t(std::min(a, b)), hi = std::uint64_t(std::max(a, b));
  return (lo << 32) | (hi & 0xffffffffu);
}

std::vector<HistoryEntry> save_history(const PairList &list, const std::int64_t *id) {
  std::vector<HistoryEntry> out;
  const std::size_t n = list.offset.empty() ? 0 : list.offset.size() - 1;
  // Counted first: growing `out` by doubling would hold two copies at its peak.
  std::size_t springs = 0;
  for (std::size_t p = 0; p < list.size(); ++p)
    springs += has_spring(list, p) ? 1 : 0;
  out.reserve(springs);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.offset[i]; p < list.offset[i + 1]; ++p) {
      if (!has_spring(list, p))
        continue;
      const std::int64_t a = id[i], b = id[list.j[p]];
      const double sign = a < b ? 1.0 : -1.0;
      out.push_back({pair_key(a, b), sign * list.hx[p], sign * list.hy[p], sign * list.hz[p]});
    }
  std::sort(out.begin(), out.end(),
            [](const HistoryEntry &l, const HistoryEntry &r) { return l.key < r.key; });
  return out;
}

void restore_history(PairList &list, const std::int64_t *id,
                     const std::vector<HistoryEntry> &saved) {
  if (saved.empty())
    return;
  const std::size_t n = list.offset.size() - 1;
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.offset[i]; p < list.offset[i + 1]; ++p) {
      const std::int64_t a = id[i], b = id[list.j[p]];
      const std::uint64_t key = pair_key(a, b);
      auto it = std::lower_bound(saved.begin(), saved.end(), key,
                                 [](const HistoryEntry &e, std::uint64_t k) { return e.key < k; });
      if (it == saved.end() || it->key != key)
        continue;
      const double sign = a < b ? 1.0 : -1.0;
      list.hx[p] = sign * it->sx;
      list.hy[p] = sign * it->sy;
      list.hz[p] = sign * it->sz;
    }
}

RowSprings save_row_springs(const PairList &list) {
  RowSprings out;
  const std::size_t n = list.offset.empty() ? 0 : list.offset.size() - 1;
  // Counted per chunk of rows, then each chunk fills its own span (the list's order).
  constexpr std::size_t kChunkRows = 1024;
  const std::size_t chunks = (n + kChunkRows - 1) / kChunkRows;
  std::vector<std::size_t> at(chunks + 1, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = chunk_rows(c, kChunkRows, n);
    std::size_t k = 0;
    for (std::size_t p = list.offset[r0]; p < list.offset[r1]; ++p)
      k += has_spring(list, p) ? 1 : 0;
    at[c + 1] = k;
  }
  for (std::size_t c = 0; c < chunks; ++c)
    at[c + 1] += at[c];
  for (auto *a : {&out.row, &out.partner})
    a->resize(at[chunks]);
  for (auto *a : {&out.sx, &out.sy, &out.sz})
    a->resize(at[chunks]);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = chunk_rows(c, kChunkRows, n);
    std::size_t k = at[c];
    for (std::size_t p = list.offset[r0]; p < list.offset[r1]; ++p) {
      if (!has_spring(list, p))
        continue;
      out.row[k] = list.i[p];
      out.partner[k] = list.j[p];
      out.sx[k] = list.hx[p];
      out.sy[k] = list.hy[p];
      out.sz[k] = list.hz[p];
      ++k;
    }
  }
  return out;
}

void restore_row_springs(PairList &list, const RowSprings &saved, const std::uint32_t *new_row) {
  const std::size_t n = list.offset.empty() ? 0 : list.offset.size() - 1, m = saved.row.size();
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
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t p = list.offset[i]; p < list.offset[i + 1]; ++p) {
      const std::uint32_t j = list.j[p], lo = std::min(std::uint32_t(i), j),
                          hi = std::max(std::uint32_t(i), j);
      for (std::uint32_t k = start[lo]; k < start[lo + 1]; ++k)
        if (higher[k] == hi) {
          // The saved spring is its row's relative to its partner: the same for this pair if
          // that row is now i, else reversed (a sign change, exact).
          const std::uint32_t e = entry[k];
          const double sign = new_row[saved.row[e]] == i ? 1.0 : -1.0;
          list.hx[p] = sign * saved.sx[e];
          list.hy[p] = sign * saved.sy[e];
          list.hz[p] = sign * saved.sz[e];
          break;
        }
    }
}

} // namespace granlift
