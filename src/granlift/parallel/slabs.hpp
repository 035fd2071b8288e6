#pragma once
// The periodic box cut along x into one slab per rank, each a run of whole cell columns of the
// engine's global cell grid (neighbor/cell_list.hpp), so that a rank's grains are whole cells
// of the global cell order. Rank r owns x in [edge[r], edge[r+1]).
#include <vector>

#include "granlift/core/box.hpp"

namespace granlift::parallel {

struct Slabs {
  Box box;
  std::vector<double> edge; // ranks + 1 edges, edge.front() = box.lo[0], edge.back() = box.hi[0]

  // `ranks` slabs of as equal a number of the `columns` cell columns as they allow (each at
  // least one column). Throws std::invalid_argument for more ranks than columns.
  static Slabs make(const Box &box, int columns, int ranks);
  int ranks() const { return int(edge.size()) - 1; }
  // The rank owning x (wrapped into the box).
  int owner(double x) const;
  // The periodic distance along x from x to rank r's slab (0 inside it).
  double distance(double x, int r) const;
};

} // namespace granlift::parallel
