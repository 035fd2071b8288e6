#include "granlift/neighbor/pair_topology.hpp"

#include <algorithm>
#include <utility>

#include "granlift/core/record.hpp"

namespace granlift {

namespace {
// The cells of one cell's half stencil that exist (z is not periodic), with the periodic
// image under which each is seen; computed once for the consecutive grains of one cell.
struct StencilCells {
  std::uint32_t cell = ~0u; // whose stencil this is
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
                      double skin, RowRange rows, Visit &&visit) {
  const double xi = x[i], yi = y[i], zi = z[i], ri = radius[i];
  const bool own = rows.has(i);
  for (int k = 0; k < st.count; ++k) {
    const std::uint32_t nc = st.index[k];
    const bool same = (nc == st.cell);
    const double sx = st.sx[k], sy = st.sy[k];
    for (std::uint32_t q = cells.start[nc]; q < cells.start[nc + 1]; ++q) {
      const std::uint32_t jj = cells.order[q];
      if ((same && jj <= i) || (!own && !rows.has(jj)))
        continue;
      const double dx = xi - x[jj] + sx, dy = yi - y[jj] + sy, dz = zi - z[jj];
      const double cut = ri + radius[jj] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        visit(jj, st.code[k]);
    }
  }
}
} // namespace

void PairTopology::build(const Box &box, const CellGrid &grid, const CellList &cells,
                         const double *x, const double *y, const double *z, const double *radius,
                         std::size_t n, double skin, RowRange rows) {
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
    const auto [r0, r1] = row_chunk(c, kChunkRows, n);
    for (std::size_t i = r0; i < r1; ++i) {
      const std::size_t before = cj.size();
      if (cells.cell[i] != st.cell)
        st.set(cells.cell[i], box, grid);
      visit_neighbours(std::uint32_t(i), st, cells, x, y, z, radius, skin, rows,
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
  resize_for_overwrite(this->i, np);
  resize_for_overwrite(j, np);
  resize_for_overwrite(image, np);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const auto [r0, r1] = row_chunk(c, kChunkRows, n);
    std::copy(chunk_j[c].begin(), chunk_j[c].end(), j.begin() + offset[r0]);
    std::copy(chunk_image[c].begin(), chunk_image[c].end(), image.begin() + offset[r0]);
    for (std::size_t r = r0; r < r1; ++r)
      std::fill(this->i.begin() + offset[r], this->i.begin() + offset[r + 1], std::uint32_t(r));
  }
}

} // namespace granlift
