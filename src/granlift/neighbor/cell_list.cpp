#include "granlift/neighbor/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace granlift {

CellGrid CellGrid::of_counts(const double lo[3], const double length[3], const int n[3]) {
  CellGrid g;
  for (int a = 0; a < 3; ++a) {
    g.n[a] = n[a];
    g.size[a] = length[a] / n[a];
    g.lo[a] = lo[a];
    g.axis[a] = a;  // x fastest
  }
  return g;
}

CellGrid CellGrid::make(const Box &box, double range) {
  double length[3];
  int n[3];
  for (int a = 0; a < 3; ++a) {
    length[a] = box.length(a);
    n[a] = std::max(1, int(std::floor(length[a] / range)));
  }
  CellGrid g = of_counts(box.lo, length, n);
  if (g.n[0] < 3 || g.n[1] < 3)
    throw std::invalid_argument("the periodic box must be at least 3 interaction ranges (" +
                                std::to_string(range) + " m) wide in x and y");
  // x slowest; of y and z the one with fewer cells fastest (ties: y).
  g.axis[2] = 0;
  g.axis[0] = g.n[2] < g.n[1] ? 2 : 1;
  g.axis[1] = 3 - g.axis[0];
  int k = 0;
  for (int a = 0; a < 3; ++a)
    g.stencil[0][a] = 0;
  for (int ox = -1; ox <= 1; ++ox)
    for (int oy = -1; oy <= 1; ++oy)
      for (int oz = -1; oz <= 1; ++oz) {
        const int o[3] = {ox, oy, oz};
        // Later in the numbering: the first non-zero offset, slowest axis first, is +1.
        int lead = 0;
        for (int r = 2; r >= 0 && lead == 0; --r)
          lead = o[g.axis[r]];
        if (lead != 1)
          continue;
        ++k;
        for (int a = 0; a < 3; ++a)
          g.stencil[k][a] = o[a];
      }
  return g;
}

void CellGrid::coords_of(double x, double y, double z, int c[3]) const {
  const double p[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) {
    // Clamped as a double: the cast of a NaN or of a huge quotient would be undefined.
    double k = std::floor((p[a] - lo[a]) / size[a]);
    if (!(k >= 0))
      k = 0;
    if (k > double(n[a] - 1))
      k = double(n[a] - 1);
    c[a] = int(k);
  }
}

int CellGrid::cell_of(double x, double y, double z) const {
  int c[3];
  coords_of(x, y, z, c);
  return int(index(c));
}

int CellGrid::neighbourhood(const int c[3], std::uint32_t out[27]) const {
  int count = 0;
  for (int oz = -1; oz <= 1; ++oz) {
    const int cz = c[2] + oz;
    if (cz < 0 || cz >= n[2])
      continue;
    for (int oy = -1; oy <= 1; ++oy)
      for (int ox = -1; ox <= 1; ++ox) {
        const int at[3] = {(c[0] + ox + n[0]) % n[0], (c[1] + oy + n[1]) % n[1], cz};
        out[count++] = index(at);
      }
  }
  std::sort(out, out + count);
  return int(std::unique(out, out + count) - out);
}

void CellList::build(const CellGrid &grid, const double *x, const double *y, const double *z,
                     std::size_t n) {
  const std::size_t nc = grid.count();
  cell.resize(n);
  start.assign(nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = std::uint32_t(grid.cell_of(x[i], y[i], z[i]));
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c)
    start[c + 1] += start[c];
  order.resize(n);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    order[fill[cell[i]]++] = std::uint32_t(i);
}

} // namespace granlift
