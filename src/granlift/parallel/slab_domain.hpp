#pragma once
// The Domain of one MPI rank (domain.hpp): its slab of whole cell columns along x
// (parallel/slabs.hpp) and a ghost column on either side, with migration at every rebuild and
// ghost updates every step (parallel/exchange.hpp). A rank's rows are put in the one-process
// order by order keys: at each rebuild every owned grain's key is its row in the one-process
// order (the ranks' owned rows one after the other, since each rank's are a run of the cell
// order), so the stable sort by cell that follows gives each rank that order restricted to its
// rows (docs/mpi.md "The target").
#include <cstdint>
#include <optional>
#include <vector>

#include "granlift/domain.hpp"
#include "granlift/parallel/comm.hpp"
#include "granlift/parallel/exchange.hpp"
#include "granlift/parallel/slabs.hpp"

namespace granlift::parallel {

// What the halo cost at the last rebuild and since (for the benchmark and docs/performance.md).
struct HaloCounts {
  std::size_t owned = 0, ghosts = 0;     // rows of this rank at the last rebuild
  std::size_t migrated = 0;              // grains sent away, over all rebuilds
  std::int64_t updates = 0;              // ghost updates (one a step)
  double update_s = 0, rebuild_s = 0;    // wall time in them
};

class SlabDomain final : public Domain {
public:
  explicit SlabDomain(const Comm &comm) : comm_(comm) {}

  std::vector<std::uint32_t> first_rows(const CellGrid &grid, const double *x, const double *y,
                                        const double *z, std::size_t n) override;
  void redistribute(const CellGrid &grid, Particles &p, std::vector<BodyHistory> &bodies,
                    std::vector<HistoryEntry> &springs, const std::vector<std::uint32_t> &own,
                    const Particles &added) override;
  PartRows settle(const CellGrid &grid, const Particles &p, const double *x, const double *y,
                  const double *z) override;
  void update_ghosts(Particles &p) override;
  void max_over_parts(std::span<double> v) const override { comm_.max_in_place(v); }
  void sum_over_parts(std::span<double> v) const override;
  void gather(Particles &p, std::vector<BodyHistory> &bodies) const override;
  void gather(std::vector<double> &v) const override;
  void gather(std::vector<HistoryEntry> &springs) const override;
  std::string first_text(const std::string &mine) const override;
  int part() const override { return comm_.rank(); }
  int parts() const override { return comm_.size(); }

  const Slabs &slabs() const { return *slabs_; }
  const HaloCounts &halo() const { return halo_; }

private:
  // The slabs of `grid` (made on the first call; the grid's columns must not change).
  const Slabs &slabs_of(const CellGrid &grid);
  // Rows of `p` (with their keys) for the ranks that hold them as ghosts: the grains of this
  // rank's first and last columns.
  Copies ghosts_of(const CellGrid &grid, const Particles &p, const std::vector<std::uint64_t> &keys,
                   const std::vector<BodyHistory> &bodies) const;

  const Comm &comm_;
  std::optional<Slabs> slabs_;
  GhostPlan plan_;
  HaloCounts halo_;
};

} // namespace granlift::parallel
