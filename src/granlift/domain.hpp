#pragma once
// One part of a box cut over several processes (docs/mpi.md): what a Simulation that steps only
// its own grains needs of the other parts. parallel/slab_domain.hpp implements it over MPI
// ranks; a Simulation without one holds the whole box, and the engine knows nothing of MPI.
//
// A part owns the grains of a run of whole cell columns along x (the slowest axis of the cell
// order, neighbor/cell_list.hpp) and holds copies, ghosts, of the grains of the columns on
// either side. Its rows are kept in the order the one-process run would give them restricted to
// its grains, so that each grain's force is the same sum in the same order (docs/mpi.md "The
// target").
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "granlift/core/particles.hpp"
#include "granlift/forces/contact_forces.hpp"
#include "granlift/neighbor/cell_list.hpp"
#include "granlift/neighbor/contact_history.hpp"
#include "granlift/neighbor/pair_topology.hpp"

namespace granlift {

// The rows of a part's arrays that are its own grains (a run: neighbor/pair_topology.hpp).
using OwnedRows = RowRange;

// After a sort: a part's own rows, and among them the run that no other part holds as ghosts
// (the others, its first and last columns, go to its neighbours every step).
struct PartRows {
  OwnedRows owned;
  RowRange interior;
};

class Domain {
public:
  virtual ~Domain() = default;

  // Where every part holds every grain of a box alike (a start, a resume), at the positions
  // (x, y, z) of n grains: the rows this part keeps, its own and its ghosts, ascending.
  virtual std::vector<std::uint32_t> first_rows(const CellGrid &grid, const double *x,
                                                const double *y, const double *z,
                                                std::size_t n) = 0;
  // At a rebuild, before the sort by cell (positions wrapped into the box). On entry the rows
  // `own` of `p` and of each body history (ascending) are this part's grains in the order of
  // the last rebuild (those removed since left out), `added` the grains added since (the same
  // on every part, after all the others in the one-process order; their body histories zero),
  // and `springs` (sorted by key) holds the springs of this part's pair list. On return `p` and
  // the body histories hold the grains this part owns now and its ghosts, in the order that the
  // one-process run's rows had before this sort; `springs` holds the springs of every pair
  // that names a grain this part owns now, from the grain's owner.
  virtual void redistribute(const CellGrid &grid, Particles &p, std::vector<BodyHistory> &bodies,
                            std::vector<HistoryEntry> &springs,
                            const std::vector<std::uint32_t> &own, const Particles &added) = 0;
  // After the sort, by the grains' positions (x, y, z) at it: this part's own rows (a run: its
  // region is whole cell columns) and their interior, and the plan by which update_ghosts fills
  // the others. Throws std::logic_error if they are not runs.
  virtual PartRows settle(const CellGrid &grid, const Particles &p, const double *x,
                          const double *y, const double *z) = 0;
  // Each step after the drift: the ghost rows' positions, velocities and spins from their
  // owners.
  virtual void update_ghosts(Particles &p) = 0;
  // Each element of `v` the largest over the parts, on every part.
  virtual void max_over_parts(std::span<double> v) const = 0;
  // Each element summed over the parts in part order: the same bits on every part.
  virtual void sum_over_parts(std::span<double> v) const = 0;
  // Every part's rows (its own: the caller passes them), appended in part order, on every part:
  // the grains with their body histories, and plain values (one or more per grain).
  virtual void gather(Particles &p, std::vector<BodyHistory> &bodies) const = 0;
  virtual void gather(std::vector<double> &v) const = 0;
  // Every part's springs, on every part, sorted by key, each key once.
  virtual void gather(std::vector<HistoryEntry> &springs) const = 0;
  // The first non-empty of the parts' texts, in part order, on every part ("" if none).
  virtual std::string first_text(const std::string &mine) const = 0;
  // This part's index and how many there are.
  virtual int part() const = 0;
  virtual int parts() const = 0;
};

// The bodies' contact counts of every part, summed (exact: integers). Their forces are summed
// from the body histories when asked (Simulation::body_totals).
inline void sum_contacts_over_parts(const Domain &d, BodyForces &f) {
  double v[kMaxBodies];
  for (std::size_t k = 0; k < kMaxBodies; ++k) v[k] = double(f.contacts[k]);
  d.sum_over_parts(v);
  for (std::size_t k = 0; k < kMaxBodies; ++k) f.contacts[k] = std::int64_t(v[k]);
}

} // namespace granlift
