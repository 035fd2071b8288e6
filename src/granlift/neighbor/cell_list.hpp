#pragma once
// Cell binning by counting sort: cells at least one interaction range wide, so every pair
// within range sits in the same or an adjacent cell. Periodic in x, y; z clamped to the box
// (clamping only merges cells, it never separates a pair).
#include <cstdint>
#include <vector>

#include "granlift/core/box.hpp"

namespace granlift {

struct CellGrid {
  int n[3] = {1, 1, 1};
  double size[3] = {1, 1, 1};
  double lo[3] = {0, 0, 0};

  // Grid whose cells are at least `range` wide. Throws std::invalid_argument if x or y holds
  // fewer than 3 cells (the half stencil would then meet a cell twice).
  static CellGrid make(const Box &box, double range);
  int cell_of(double x, double y, double z) const;
  std::size_t count() const { return std::size_t(n[0]) * n[1] * n[2]; }
};

struct CellList {
  std::vector<std::uint32_t> start;  // count() + 1 offsets into `order`
  std::vector<std::uint32_t> order;  // particle indices grouped by cell, ascending within a cell
  std::vector<std::uint32_t> cell;   // cell of each particle

  void build(const CellGrid &grid, const double *x, const double *y, const double *z,
             std::size_t n);
};

} // namespace granlift
