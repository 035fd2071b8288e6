#include "granlift/neighbor/pair_list.hpp"

namespace granlift {

void PairList::build(const Box &box, const CellGrid &grid, const CellList &cells, const double *x,
                     const double *y, const double *z, const double *radius, std::size_t n,
                     double skin, RowRange rows) {
  topo.build(box, grid, cells, x, y, z, radius, n, skin, rows);
  contacts.reset(topo.size());
  reschedule();
}

} // namespace granlift
