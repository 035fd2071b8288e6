#include "granlift/parallel/slab_domain.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace granlift::parallel {

namespace {

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

int column_of(const CellGrid &grid, const Particles &p, std::size_t i) {
  int c[3];
  grid.coords_of(p.x[i], p.y[i], p.z[i], c);
  return c[0];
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

void keep_rows(const std::vector<std::uint32_t> &rows, Particles &p,
               std::vector<BodyHistory> &bodies) {
  p.permute(rows);
  for (BodyHistory &h : bodies) {
    permute_fields(h, rows);
    h.known_zero.clear();
  }
}

} // namespace

const Slabs &SlabDomain::slabs_of(const CellGrid &grid) {
  if (!slabs_)
    slabs_ = Slabs::make(grid, comm_.size());
  else if (slabs_->columns() != grid.n[0])
    throw std::logic_error("the cell grid's columns changed under a decomposed run");
  return *slabs_;
}

Copies SlabDomain::ghosts_of(const CellGrid &grid, const Particles &p,
                             const std::vector<std::uint64_t> &keys,
                             const std::vector<BodyHistory> &bodies) const {
  std::vector<std::vector<std::uint32_t>> to(comm_.size());
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    int ranks[2];
    const int n = slabs_->ghost_ranks(column_of(grid, p, i), ranks);
    for (int k = 0; k < n; ++k)
      to[ranks[k]].push_back(i);
  }
  return copy_rows(comm_, to, p, keys, bodies);
}

void SlabDomain::redistribute(const CellGrid &grid, Particles &p, std::vector<BodyHistory> &bodies,
                              std::vector<HistoryEntry> &springs, OwnedRows owned, bool first) {
  const auto t0 = clock_type::now();
  const Slabs &s = slabs_of(grid);
  const int me = comm_.rank();
  if (first) {
    // Every rank holds every grain in one order: its own and its ghosts keep that order.
    std::vector<std::uint32_t> mine, held;
    for (std::uint32_t i = 0; i < p.size(); ++i) {
      const int c = column_of(grid, p, i);
      int ranks[2];
      const int n = s.ghost_ranks(c, ranks);
      if (s.owner_of_column(c) == me)
        mine.push_back(i), held.push_back(i);
      else if (std::find(ranks, ranks + n, me) != ranks + n)
        held.push_back(i);
    }
    Particles own = p;
    own.permute(mine);
    keep_springs_naming(own, springs);
    keep_rows(held, p, bodies);
    halo_.rebuild_s += seconds_since(t0);
    return;
  }
  // 1. This rank's own grains, keyed by their row in the one-process order.
  std::vector<std::uint32_t> rows(owned.size());
  for (std::size_t k = 0; k < rows.size(); ++k)
    rows[k] = std::uint32_t(owned.begin + k);
  keep_rows(rows, p, bodies);
  keep_springs_naming(p, springs);
  const std::uint64_t count = p.size();
  std::uint64_t offset = 0;
  const auto counts = comm_.all_gather(
      std::span(reinterpret_cast<const std::byte *>(&count), sizeof count));
  for (int r = 0; r < me; ++r) {
    std::uint64_t n = 0;
    std::memcpy(&n, counts[r].data(), sizeof n);
    offset += n;
  }
  std::vector<std::uint64_t> keys(p.size());
  for (std::size_t i = 0; i < keys.size(); ++i)
    keys[i] = offset + i;
  // 2. Each to the rank whose slab holds it now, with its springs and body rows.
  std::vector<int> dest(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    dest[i] = s.owner_of_column(column_of(grid, p, i));
  halo_.migrated += migrate(comm_, dest, p, keys, bodies, springs).sent;
  // 3. The ghosts, and everything in the order of the keys.
  Copies g = ghosts_of(grid, p, keys, bodies);
  p.append(g.grains);
  keys.insert(keys.end(), g.keys.begin(), g.keys.end());
  for (std::size_t b = 0; b < bodies.size(); ++b)
    append_fields(bodies[b], g.bodies[b]);
  put_in_key_order(p, keys, bodies);
  halo_.rebuild_s += seconds_since(t0);
}

PartRows SlabDomain::settle(const CellGrid &grid, const Particles &p) {
  const auto t0 = clock_type::now();
  const int me = comm_.rank();
  std::vector<std::vector<std::uint32_t>> ghosts(comm_.size());
  OwnedRows own{p.size(), 0};
  RowRange inner{p.size(), 0};
  std::size_t n = 0, n_inner = 0;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const int c = column_of(grid, p, i), owner = slabs_->owner_of_column(c);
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

void SlabDomain::sum_over_parts(std::span<double> v) const {
  const std::vector<double> s = comm_.sum_in_rank_order(v);
  std::copy(s.begin(), s.end(), v.begin());
}

} // namespace granlift::parallel
