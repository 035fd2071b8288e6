#pragma once
// The periodic box cut along x into one slab per rank, each a run of whole cell columns of the
// engine's cell grid (neighbor/cell_list.hpp: x is the slowest axis of its order), so that a
// rank's grains are a run of the cell order. Rank r owns the columns [first[r], first[r+1]).
// A grain's column is the grid's (CellGrid::coords_of), so a slab's edge is where the cells'.
#include <vector>

#include "granlift/neighbor/cell_list.hpp"

namespace granlift::parallel {

// Fewest columns a slab may have: a pair's grains lie in one column or two neighbouring ones,
// so a rank's rows (its columns and a ghost column on either side) then keep the pair list's
// test of near and far rows (neighbor/pair_schedule.cpp) the same as the whole box's.
inline constexpr int kMinSlabColumns = 3;

struct Slabs {
  std::vector<int> first; // ranks + 1: first.front() = 0, first.back() = the grid's columns

  // `ranks` slabs of as equal a number of the grid's x columns as they allow. Throws
  // std::invalid_argument, with the numbers, if a slab would have under kMinSlabColumns.
  static Slabs make(const CellGrid &grid, int ranks);
  int ranks() const { return int(first.size()) - 1; }
  int columns() const { return first.back(); }
  // The rank owning column c (taken modulo the columns).
  int owner_of_column(int c) const;
  // The cell column of the grain at (x, y, z) (its cell's x index), and the rank owning it.
  static int column(const CellGrid &grid, double x, double y, double z);
  int owner(const CellGrid &grid, double x, double y, double z) const;
  // The other ranks whose slabs touch column c (the owners of c - 1 and c + 1, periodic), each
  // once, ascending: the ranks that hold the grains of column c as ghosts. Returns how many it
  // wrote into `out`.
  int ghost_ranks(int c, int out[2]) const;
};

} // namespace granlift::parallel
