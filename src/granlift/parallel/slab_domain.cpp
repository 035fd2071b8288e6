#include "granlift/parallel/slab_domain.hpp"

#include "granlift/parallel/message.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace granlift::parallel {

namespace {

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// The springs that name one of `p`'s grains (the others, of pairs between two ghosts, were
// never kept up to date here).
void keep_springs_naming(const Particles &p, std::vector<HistoryEntry> &springs) {
  const std::unordered_set<std::int64_t> ids(p.id.begin(), p.id.end());
  std::erase_if(springs, [&](const HistoryEntry &e) {
    const auto [a, b] = ids_of_key(e.key);
    return !ids.count(a) && !ids.count(b);
  });
}

} // namespace

const Slabs &SlabDomain::slabs_of(const CellGrid &grid) {
  if (!slabs_)
    slabs_ = Slabs::make(grid, comm_.size());
  else if (slabs_->columns() != grid.n[0])
    throw std::logic_error(
        "the cell grid's columns changed under a decomposed run: a grain larger than the run "
        "was set up for arrived (SimulationSetup::largest_radius sizes the grid from the start)");
  return *slabs_;
}

Copies SlabDomain::ghosts_of(const CellGrid &grid, const Particles &p,
                             const std::vector<std::uint64_t> &keys,
                             const std::vector<BodyHistory> &bodies) const {
  std::vector<std::vector<std::uint32_t>> to(comm_.size());
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    int ranks[2];
    const int n = slabs_->ghost_ranks(Slabs::column(grid, p.x[i], p.y[i], p.z[i]), ranks);
    for (int k = 0; k < n; ++k)
      to[ranks[k]].push_back(i);
  }
  return copy_rows(comm_, to, p, keys, bodies);
}

std::vector<std::uint32_t> SlabDomain::first_rows(const CellGrid &grid, const double *x,
                                                  const double *y, const double *z,
                                                  std::size_t n) {
  const Slabs &s = slabs_of(grid);
  const int me = comm_.rank();
  std::vector<std::uint32_t> held;
  for (std::uint32_t i = 0; i < n; ++i) {
    const int c = Slabs::column(grid, x[i], y[i], z[i]);
    int ranks[2];
    const int k = s.ghost_ranks(c, ranks);
    if (s.owner_of_column(c) == me || std::find(ranks, ranks + k, me) != ranks + k)
      held.push_back(i);
  }
  return held;
}

void SlabDomain::redistribute(const CellGrid &grid, Particles &p, std::vector<BodyHistory> &bodies,
                              std::vector<HistoryEntry> &springs,
                              const std::vector<std::uint32_t> &own, const Particles &added) {
  const auto t0 = clock_type::now();
  const Slabs &s = slabs_of(grid);
  const int me = comm_.rank();
  // 1. This rank's own grains, keyed by their row in the one-process order.
  permute_grains(p, bodies, own);
  keep_springs_naming(p, springs);
  const std::uint64_t count = p.size();
  std::uint64_t offset = 0, total = 0;
  const auto counts = comm_.all_gather(
      std::span(reinterpret_cast<const std::byte *>(&count), sizeof count));
  for (int r = 0; r < comm_.size(); ++r) {
    std::uint64_t n = 0;
    std::memcpy(&n, counts[r].data(), sizeof n);
    offset += r < me ? n : 0;
    total += n;
  }
  std::vector<std::uint64_t> keys(p.size());
  for (std::size_t i = 0; i < keys.size(); ++i)
    keys[i] = offset + i;
  // 2. Each to the rank whose slab holds it now, with its springs and body rows; of the grains
  // added, those in this slab (after all the others).
  std::vector<int> dest(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    dest[i] = s.owner(grid, p.x[i], p.y[i], p.z[i]);
  halo_.migrated += migrate(comm_, dest, p, keys, bodies, springs).sent;
  std::vector<std::uint32_t> mine;
  for (std::uint32_t k = 0; k < added.size(); ++k)
    if (s.owner(grid, added.x[k], added.y[k], added.z[k]) == me)
      mine.push_back(k);
  Particles arriving = added;
  arriving.permute(mine);
  p.append(arriving);
  for (const std::uint32_t k : mine)
    keys.push_back(total + k);
  for (BodyHistory &h : bodies)
    h.resize(p.size());
  // 3. The ghosts, and everything in the order of the keys.
  Copies g = ghosts_of(grid, p, keys, bodies);
  p.append(g.grains);
  keys.insert(keys.end(), g.keys.begin(), g.keys.end());
  for (std::size_t b = 0; b < bodies.size(); ++b)
    append_fields(bodies[b], g.bodies[b]);
  put_in_key_order(p, keys, bodies);
  halo_.rebuild_s += seconds_since(t0);
}

PartRows SlabDomain::settle(const CellGrid &grid, const Particles &p, const double *x,
                            const double *y, const double *z) {
  const auto t0 = clock_type::now();
  const int me = comm_.rank();
  std::vector<std::vector<std::uint32_t>> ghosts(comm_.size());
  OwnedRows own{p.size(), 0};
  RowRange inner{p.size(), 0};
  std::size_t n = 0, n_inner = 0;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const int c = Slabs::column(grid, x[i], y[i], z[i]), owner = slabs_->owner_of_column(c);
    if (owner != me) {
      ghosts[owner].push_back(i);
      continue;
    }
    own.begin = std::min<std::size_t>(own.begin, i);
    own.end = i + 1;
    ++n;
    int others[2];
    if (slabs_->ghost_ranks(c, others) == 0) {
      inner.begin = std::min<std::size_t>(inner.begin, i);
      inner.end = i + 1;
      ++n_inner;
    }
  }
  if (n == 0)
    own = {0, 0};
  if (n_inner == 0)
    inner = {own.begin, own.begin};
  if (own.size() != n || inner.size() != n_inner)
    throw std::logic_error("rank " + std::to_string(me) +
                           ": its own grains are not a run of rows after the sort by cell");
  plan_ = plan_ghosts(comm_, p, ghosts);
  halo_.owned = n;
  halo_.ghosts = p.size() - n;
  halo_.rebuild_s += seconds_since(t0);
  return {own, inner};
}

void SlabDomain::update_ghosts(Particles &p) {
  const auto t0 = clock_type::now();
  parallel::update_ghosts(comm_, plan_, p);
  ++halo_.updates;
  halo_.update_s += seconds_since(t0);
}

void SlabDomain::gather(Particles &p, std::vector<BodyHistory> &bodies) const {
  std::vector<std::uint32_t> rows(p.size());
  std::iota(rows.begin(), rows.end(), 0u);
  Bytes mine;
  put_grain_rows(mine, rows, p, bodies);
  Particles all;
  std::vector<BodyHistory> all_bodies(bodies.size());
  for (const Bytes &part : comm_.all_gather(mine)) {
    BlockReader reader(part);
    take_grain_rows(reader, all, all_bodies);
  }
  p = std::move(all);
  bodies = std::move(all_bodies);
}

void SlabDomain::gather(std::vector<double> &v) const {
  std::vector<double> all;
  for (const Bytes &part : comm_.all_gather(bytes_of(v)))
    append_values(all, part);
  v = std::move(all);
}

void SlabDomain::gather(std::vector<HistoryEntry> &springs) const {
  std::vector<HistoryEntry> all;
  for (const Bytes &part : comm_.all_gather(bytes_of(springs)))
    append_values(all, part);
  springs.clear();
  merge_springs(springs, std::move(all));
}

std::string SlabDomain::first_text(const std::string &mine) const {
  for (const Bytes &b : comm_.all_gather(std::span(reinterpret_cast<const std::byte *>(mine.data()),
                                                   mine.size())))
    if (!b.empty())
      return std::string(reinterpret_cast<const char *>(b.data()), b.size());
  return {};
}

void SlabDomain::sum_over_parts(std::span<double> v) const {
  const std::vector<double> s = comm_.sum_in_rank_order(v);
  std::copy(s.begin(), s.end(), v.begin());
}

} // namespace granlift::parallel
