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
  // Cells are numbered with axis[0] fastest and axis[2] slowest. The slowest is x, so that a
  // slab of whole cell columns along x (one rank's part of the box, docs/mpi.md) is a run of
  // the cell order, and a cell's neighbours lie within one slab across y and z (the particles
  // are sorted in this order: what the pair pass reads of neighbours then stays in cache however
  // long the box). Of y and z, the one with fewer cells is fastest (ties: y).
  int axis[3] = {1, 2, 0};  // make's for a box of more cells in z than y; of_counts: x, y, z
  // Own cell plus the 13 neighbours that come later in that order (offsets along x, y, z):
  // each unordered pair of adjacent cells is visited once.
  int stencil[14][3] = {};

  // Grid whose cells are at least `range` wide. Throws std::invalid_argument if x or y holds
  // fewer than 3 cells (the half stencil would then meet a cell twice).
  static CellGrid make(const Box &box, double range);
  // Grid of n[a] >= 1 cells over [lo[a], lo[a] + length[a]) along each axis, numbered x fastest,
  // without the half stencil: for finding a point's neighbours among binned points
  // (neighbourhood below), however few cells an axis holds.
  static CellGrid of_counts(const double lo[3], const double length[3], const int n[3]);
  // Integer coordinates of the cell holding the point; NaN and out-of-range coordinates land
  // in the edge cells.
  void coords_of(double x, double y, double z, int c[3]) const;
  int cell_of(double x, double y, double z) const;
  // The distinct cells within one cell of c along each axis (periodic in x, y; z cut at the
  // grid's ends) in ascending index: 27, fewer where an axis holds under 3 cells. Returns how
  // many it wrote into `out`.
  int neighbourhood(const int c[3], std::uint32_t out[27]) const;
  // Index of the cell at integer coordinates c (x, y, z), and back.
  std::uint32_t index(const int c[3]) const {
    return std::uint32_t((c[axis[2]] * n[axis[1]] + c[axis[1]]) * n[axis[0]] + c[axis[0]]);
  }
  void coords(std::uint32_t cell, int c[3]) const {
    c[axis[0]] = int(cell % std::uint32_t(n[axis[0]]));
    cell /= std::uint32_t(n[axis[0]]);
    c[axis[1]] = int(cell % std::uint32_t(n[axis[1]]));
    c[axis[2]] = int(cell / std::uint32_t(n[axis[1]]));
  }
  std::size_t count() const { return std::size_t(n[0]) * n[1] * n[2]; }
};

struct CellList {
  std::vector<std::uint32_t> start; // count() + 1 offsets into `order`
  std::vector<std::uint32_t> order; // particle indices grouped by cell, ascending within a cell
  std::vector<std::uint32_t> cell;  // cell of each particle

  void build(const CellGrid &grid, const double *x, const double *y, const double *z,
             std::size_t n);
};

} // namespace granlift
