#include "granlift/parallel/slabs.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace granlift::parallel {

Slabs Slabs::make(const CellGrid &grid, int ranks) {
  const int columns = grid.n[0];
  if (ranks < 1 || columns < kMinSlabColumns * ranks)
    throw std::invalid_argument(
        "cannot cut the box's " + std::to_string(columns) + " cell columns along x into " +
        std::to_string(ranks) + " slabs of at least " + std::to_string(kMinSlabColumns) +
        " each: use at most " + std::to_string(std::max(1, columns / kMinSlabColumns)) +
        " ranks for this box");
  Slabs s;
  for (int r = 0; r <= ranks; ++r)
    s.first.push_back(int(long(r) * columns / ranks));
  return s;
}

int Slabs::owner_of_column(int c) const {
  const int n = columns();
  c = ((c % n) + n) % n;
  return int(std::upper_bound(first.begin(), first.end(), c) - first.begin()) - 1;
}

int Slabs::column(const CellGrid &grid, double x, double y, double z) {
  int c[3];
  grid.coords_of(x, y, z, c);
  return c[0];
}

int Slabs::owner(const CellGrid &grid, double x, double y, double z) const {
  return owner_of_column(column(grid, x, y, z));
}

int Slabs::ghost_ranks(int c, int out[2]) const {
  const int own = owner_of_column(c), below = owner_of_column(c - 1),
            above = owner_of_column(c + 1);
  int n = 0;
  for (const int r : {std::min(below, above), std::max(below, above)})
    if (r != own && (n == 0 || out[n - 1] != r))
      out[n++] = r;
  return n;
}

} // namespace granlift::parallel
