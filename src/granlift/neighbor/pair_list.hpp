#pragma once
// The pair list the force pass runs over: which grains are pairs (PairTopology), what each pair
// carries (ContactState) and how the pass shares the list out to the threads (PairSchedule).
#include <cstddef>

#include "granlift/neighbor/contact_state.hpp"
#include "granlift/neighbor/pair_schedule.hpp"
#include "granlift/neighbor/pair_topology.hpp"

namespace granlift {

struct PairList {
  PairTopology topo;
  ContactState contacts; // one entry per pair of topo
  PairSchedule schedule; // derived from topo

  std::size_t size() const { return topo.size(); }

  // List all pairs closer than r_i + r_j + skin with a grain in `rows` (PairTopology::build),
  // every pair's contact state zero, and schedule it.
  void build(const Box &box, const CellGrid &grid, const CellList &cells, const double *x,
             const double *y, const double *z, const double *radius, std::size_t n,
             double skin, RowRange rows = {});
  // The schedule again from topo (after filling topo by hand, with other min_rows or another
  // number of segments: 0, one per thread).
  void reschedule(std::size_t min_rows = 128, std::size_t segments = 0) {
    schedule = make_schedule(topo, min_rows, segments);
  }
};

} // namespace granlift
