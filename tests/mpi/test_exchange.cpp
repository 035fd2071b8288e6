// The MPI layer (src/granlift/parallel), run under mpirun on 2 and 3 ranks: the slabs, the
// migration of grains to their owners with every field, their springs with the bodies and the
// contact springs that name them, the ghosts, and sums that do not depend on timing.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <mpi.h>

#include "granlift/parallel/exchange.hpp"
#include "granlift/parallel/slabs.hpp"

namespace granlift::parallel {
namespace {

constexpr double kLx = 0.05, kLy = 0.015, kLz = 0.02;
constexpr int kColumns = 12; // cell columns along x

// The same grains on every rank (a fixed seed), anywhere in the box, some outside it along x
// (a drift past the periodic face before the wrap).
double box_wrapped(double x) { return make_box(kLx, kLy, kLz).wrap(0, x); }

Particles all_grains(std::size_t n) {
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    const double pos[3] = {(1.1 * u(rng) - 0.05) * kLx, u(rng) * kLy, u(rng) * kLz};
    const double vel[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
    const double omega[3] = {u(rng), -u(rng), 1e-300 * u(rng)};
    p.push_back(std::int64_t(3 * k + 1), pos, vel, omega, 1e-3 * (0.9 + 0.2 * u(rng)), 2500,
                std::uint8_t(k % 3));
    p.fx.back() = u(rng), p.ty.back() = -u(rng);
  }
  return p;
}

// A body history per body whose values name their grain and body (to see them travel).
std::vector<BodyHistory> histories_of(const Particles &p, int bodies) {
  std::vector<BodyHistory> h(bodies);
  for (int b = 0; b < bodies; ++b) {
    h[b].resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      h[b].sx[i] = double(p.id[i]) + 0.25 * b;
      h[b].fz[i] = -double(p.id[i]) * (b + 1);
    }
  }
  return h;
}

Bytes row_of(const Particles &p, std::uint32_t i) {
  Bytes b;
  const std::uint32_t rows[1] = {i};
  pack_rows(p, rows, b);
  return b;
}

// id -> every field of the grain, as bytes.
std::map<std::int64_t, Bytes> by_id(const Particles &p) {
  std::map<std::int64_t, Bytes> m;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    m[p.id[i]] = row_of(p, i);
  return m;
}

// Every rank's grains, gathered.
Particles gathered(const Comm &comm, const Particles &mine) {
  Bytes b;
  std::vector<std::uint32_t> rows(mine.size());
  for (std::uint32_t i = 0; i < rows.size(); ++i)
    rows[i] = i;
  pack_rows(mine, rows, b);
  Particles all;
  for (const Bytes &part : comm.all_gather(b))
    unpack_rows(all, part);
  return all;
}

// The engine's cell grid of the test box: kColumns columns along x.
CellGrid grid_of() {
  return CellGrid::make(make_box(kLx, kLy, kLz), 0.999 * kLx / kColumns);
}

// Each grain's order key: its row in `all`.
std::vector<std::uint64_t> keys_of(const Particles &mine, const Particles &all) {
  std::map<std::int64_t, std::uint64_t> row;
  for (std::uint64_t k = 0; k < all.size(); ++k)
    row[all.id[k]] = k;
  std::vector<std::uint64_t> keys;
  for (const std::int64_t id : mine.id)
    keys.push_back(row.at(id));
  return keys;
}

// Rank r starts with the grains k % size == r: most of them are another rank's.
Particles dealt(const Comm &comm, const Particles &all) {
  std::vector<std::uint32_t> rows;
  for (std::uint32_t k = 0; k < all.size(); ++k)
    if (int(k % std::uint32_t(comm.size())) == comm.rank())
      rows.push_back(k);
  Bytes b;
  pack_rows(all, rows, b);
  Particles mine;
  unpack_rows(mine, b);
  return mine;
}

std::vector<int> owners_of(const Slabs &slabs, const CellGrid &grid, const Particles &p) {
  std::vector<int> dest;
  for (std::size_t i = 0; i < p.size(); ++i)
    dest.push_back(slabs.owner(grid, box_wrapped(p.x[i]), p.y[i], p.z[i]));
  return dest;
}

// Grains `all` dealt out and migrated to their owners (no body histories, no springs), with
// their keys.
Particles on_owners(const Comm &comm, const Slabs &slabs, const Particles &all,
                    std::vector<std::uint64_t> &keys) {
  Particles mine = dealt(comm, all);
  keys = keys_of(mine, all);
  std::vector<BodyHistory> none;
  std::vector<HistoryEntry> springs;
  migrate(comm, owners_of(slabs, grid_of(), mine), mine, keys, none, springs);
  return mine;
}

TEST(Slabs, EachRankOwnsARunOfAtLeastThreeWholeCellColumns) {
  const Comm comm;
  const CellGrid grid = grid_of();
  ASSERT_EQ(grid.n[0], kColumns);
  const Slabs s = Slabs::make(grid, comm.size());
  ASSERT_EQ(s.ranks(), comm.size());
  EXPECT_EQ(s.first.front(), 0);
  EXPECT_EQ(s.columns(), kColumns);
  for (int r = 0; r < s.ranks(); ++r) {
    EXPECT_GE(s.first[r + 1] - s.first[r], kMinSlabColumns);
    for (int c = s.first[r]; c < s.first[r + 1]; ++c) {
      EXPECT_EQ(s.owner_of_column(c), r);
      // A grain in the middle of the column is the column's.
      EXPECT_EQ(s.owner(grid, (c + 0.5) * kLx / kColumns, 0.5 * kLy, 0.5 * kLz), r);
    }
  }
  EXPECT_EQ(s.owner_of_column(-1), s.ranks() - 1); // periodic
  EXPECT_EQ(s.owner_of_column(kColumns), 0);
  // The ghosts of a slab's edge columns are its neighbours' (each once).
  int g[2];
  const int n = s.ghost_ranks(0, g);
  if (comm.size() == 1)
    EXPECT_EQ(n, 0);
  else {
    ASSERT_EQ(n, 1); // column 0: only the last rank touches it from outside
    EXPECT_EQ(g[0], s.ranks() - 1);
    EXPECT_EQ(s.ghost_ranks(1, g), 0); // an inner column of a slab of three or more
  }
  EXPECT_THROW(Slabs::make(grid, kColumns / kMinSlabColumns + 1), std::invalid_argument);
}

TEST(Migration, EachGrainReachesItsOwnerWithEveryFieldBitForBit) {
  const Comm comm;
  const CellGrid grid = grid_of();
  const Slabs slabs = Slabs::make(grid, comm.size());
  const Particles all = all_grains(600);
  Particles mine = dealt(comm, all);
  std::vector<std::uint64_t> keys = keys_of(mine, all);
  std::vector<BodyHistory> bodies = histories_of(mine, 3);
  std::vector<HistoryEntry> springs;
  const MigrationCount n =
      migrate(comm, owners_of(slabs, grid, mine), mine, keys, bodies, springs);
  EXPECT_GT(n.sent, 0u);
  for (std::size_t i = 0; i < mine.size(); ++i)
    ASSERT_EQ(owners_of(slabs, grid, mine)[i], comm.rank()) << "grain " << mine.id[i];
  // Every grain once, over all ranks, unchanged, with its key.
  const Particles back = gathered(comm, mine);
  EXPECT_EQ(back.size(), all.size());
  EXPECT_EQ(by_id(back), by_id(all));
  EXPECT_EQ(keys, keys_of(mine, all));
  // The body histories came with their grains.
  for (int b = 0; b < 3; ++b) {
    ASSERT_EQ(bodies[b].sx.size(), mine.size());
    EXPECT_TRUE(bodies[b].known_zero.empty());
    for (std::size_t i = 0; i < mine.size(); ++i) {
      EXPECT_EQ(bodies[b].sx[i], double(mine.id[i]) + 0.25 * b);
      EXPECT_EQ(bodies[b].fz[i], -double(mine.id[i]) * (b + 1));
    }
  }
  // A second migration has nothing to move.
  const MigrationCount again =
      migrate(comm, owners_of(slabs, grid, mine), mine, keys, bodies, springs);
  EXPECT_EQ(again.sent + again.received, 0u);
}

TEST(Migration, PutsAllItsGrainsInTheOrderOfTheirKeys) {
  const Comm comm;
  const Slabs slabs = Slabs::make(grid_of(), comm.size());
  const Particles all = all_grains(300);
  std::vector<std::uint64_t> keys;
  const Particles mine = on_owners(comm, slabs, all, keys);
  // Expected: the grains this rank owns, in their order in `all` (their keys).
  std::vector<std::int64_t> expected;
  const std::vector<int> owner = owners_of(slabs, grid_of(), all);
  for (std::uint32_t k = 0; k < all.size(); ++k)
    if (owner[k] == comm.rank())
      expected.push_back(all.id[k]);
  EXPECT_EQ(mine.id, expected);
  EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
}

TEST(Migration, TheSpringsOfALeavingGrainGoWithIt) {
  const Comm comm;
  const Slabs slabs = Slabs::make(grid_of(), comm.size());
  const Particles all = all_grains(200);
  Particles mine = dealt(comm, all);
  std::vector<std::uint64_t> keys = keys_of(mine, all);
  // Springs (tangential and rolling) between each pair of consecutive grains this rank holds,
  // valued by their key.
  std::vector<HistoryEntry> springs;
  for (std::size_t i = 0; i + 1 < mine.size(); ++i) {
    const std::uint64_t key = pair_key(mine.id[i], mine.id[i + 1]);
    springs.push_back({key, {double(key % 1000), -1.0, 1e-9, double(key % 7), 2.0, -3e-9}});
  }
  std::sort(springs.begin(), springs.end(),
            [](const HistoryEntry &a, const HistoryEntry &b) { return a.key < b.key; });
  const std::vector<HistoryEntry> before = springs;
  std::vector<BodyHistory> none;
  migrate(comm, owners_of(slabs, grid_of(), mine), mine, keys, none, springs);
  EXPECT_TRUE(std::is_sorted(springs.begin(), springs.end(),
                             [](const HistoryEntry &a, const HistoryEntry &b) { return a.key < b.key; }));
  // Each grain here has every spring that named it anywhere before (each with its value).
  std::set<std::int64_t> here(mine.id.begin(), mine.id.end());
  const auto values = [](const HistoryEntry &e) {
    return std::vector<double>(std::begin(e.s), std::end(e.s));
  };
  std::map<std::uint64_t, std::vector<double>> now;
  for (const HistoryEntry &e : springs)
    now[e.key] = values(e);
  Bytes b(before.size() * sizeof(HistoryEntry));
  if (!before.empty())
    std::memcpy(b.data(), before.data(), b.size());
  for (const Bytes &part : comm.all_gather(b))
    for (std::size_t k = 0; k < part.size() / sizeof(HistoryEntry); ++k) {
      HistoryEntry e;
      std::memcpy(&e, part.data() + k * sizeof(HistoryEntry), sizeof e);
      const auto [a, c] = ids_of_key(e.key);
      if (here.count(a) || here.count(c)) {
        ASSERT_TRUE(now.count(e.key)) << "spring " << a << "-" << c;
        EXPECT_EQ(now[e.key], values(e));
      }
    }
}

// The rows of this rank's grains that each other rank holds as ghosts: those of the columns
// next to its slab.
std::vector<std::vector<std::uint32_t>> ghost_rows_for(const Comm &comm, const Slabs &slabs,
                                                       const Particles &mine) {
  std::vector<std::vector<std::uint32_t>> to(comm.size());
  const CellGrid grid = grid_of();
  for (std::uint32_t i = 0; i < mine.size(); ++i) {
    int c[3], g[2];
    grid.coords_of(box_wrapped(mine.x[i]), mine.y[i], mine.z[i], c);
    const int n = slabs.ghost_ranks(c[0], g);
    for (int k = 0; k < n; ++k)
      to[g[k]].push_back(i);
  }
  return to;
}

TEST(Ghosts, AreTheNeighbourColumnsGrainsEveryFieldInKeyOrder) {
  const Comm comm;
  const CellGrid grid = grid_of();
  const Slabs slabs = Slabs::make(grid, comm.size());
  const Particles all = all_grains(800);
  std::vector<std::uint64_t> keys;
  const Particles mine = on_owners(comm, slabs, all, keys);
  const std::vector<BodyHistory> bodies = histories_of(mine, 2);
  const Copies g = copy_rows(comm, ghost_rows_for(comm, slabs, mine), mine, keys, bodies);
  // Expected: every grain of another rank in a column next to this slab, as it is there, in
  // the order of `all`.
  const int lo = slabs.first[comm.rank()] - 1, hi = slabs.first[comm.rank() + 1];
  std::vector<std::int64_t> expected;
  std::map<std::int64_t, Bytes> rows;
  for (std::uint32_t k = 0; k < all.size(); ++k) {
    int c[3];
    grid.coords_of(box_wrapped(all.x[k]), all.y[k], all.z[k], c);
    const bool next = c[0] == (lo + kColumns) % kColumns || c[0] == hi % kColumns;
    if (slabs.owner_of_column(c[0]) != comm.rank() && next) {
      expected.push_back(all.id[k]);
      rows[all.id[k]] = row_of(all, k);
    }
  }
  EXPECT_EQ(g.grains.id, expected); // each once, even where one rank is both neighbours
  EXPECT_EQ(by_id(g.grains), rows);
  EXPECT_EQ(g.keys, keys_of(g.grains, all));
  ASSERT_EQ(g.bodies.size(), 2u);
  for (std::size_t i = 0; i < g.grains.size(); ++i)
    EXPECT_EQ(g.bodies[1].sx[i], double(g.grains.id[i]) + 0.25);
  if (comm.size() > 1)
    EXPECT_GT(g.grains.size(), 0u);
}

TEST(Ghosts, FollowTheirOwnersMotionBetweenRebuilds) {
  const Comm comm;
  const Slabs slabs = Slabs::make(grid_of(), comm.size());
  const Particles all = all_grains(800);
  std::vector<std::uint64_t> keys;
  Particles here = on_owners(comm, slabs, all, keys);
  const std::size_t owned = here.size();
  const std::vector<BodyHistory> none;
  const Copies g = copy_rows(comm, ghost_rows_for(comm, slabs, here), here, keys, none);
  // One array: the owned grains, then the ghosts, by owner.
  here.append(g.grains);
  std::vector<std::vector<std::uint32_t>> ghosts(comm.size());
  const std::vector<int> owner = owners_of(slabs, grid_of(), here);
  for (std::uint32_t i = std::uint32_t(owned); i < here.size(); ++i)
    ghosts[owner[i]].push_back(i);
  const GhostPlan plan = plan_ghosts(comm, here, ghosts);
  const Particles made = here;
  // The owners move, spin and change speed (as steps do); forces change too, which ghosts
  // do not need.
  for (std::size_t i = 0; i < owned; ++i) {
    here.x[i] += 1e-5 * double(i % 7), here.z[i] -= 2e-6, here.vy[i] *= -1.5;
    here.wz[i] += 3.0, here.fx[i] = 42.0;
  }
  update_ghosts(comm, plan, here);
  // Expected: each ghost as its owner now is, in motion; as it was made otherwise.
  Particles own = here;
  std::vector<std::uint32_t> first(owned);
  for (std::uint32_t i = 0; i < owned; ++i)
    first[i] = i;
  own.permute(first);
  const Particles everyone = gathered(comm, own);
  std::map<std::int64_t, std::uint32_t> row_of_id;
  for (std::uint32_t k = 0; k < everyone.size(); ++k)
    row_of_id[everyone.id[k]] = k;
  for (std::size_t k = owned; k < here.size(); ++k) {
    const std::uint32_t o = row_of_id.at(here.id[k]);
    for (auto member : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx,
                        &Particles::vy, &Particles::vz, &Particles::wx, &Particles::wy,
                        &Particles::wz})
      ASSERT_EQ((here.*member)[k], (everyone.*member)[o]) << "ghost " << here.id[k];
    EXPECT_EQ(here.fx[k], made.fx[k]);
    EXPECT_EQ(here.radius[k], made.radius[k]);
  }
  // A plan asking a rank for a grain it does not own is refused (by that rank).
  // Each rank asks the next one for one of its own grains of an inner column, which the next
  // rank holds not even as a ghost.
  if (comm.size() > 1) {
    const std::vector<std::vector<std::uint32_t>> to = ghost_rows_for(comm, slabs, own);
    std::uint32_t inner = 0;
    while (std::any_of(to.begin(), to.end(), [&](const auto &rows) {
      return std::find(rows.begin(), rows.end(), inner) != rows.end();
    }))
      ++inner;
    ASSERT_LT(inner, owned);
    std::vector<std::vector<std::uint32_t>> wrong = ghosts;
    wrong[(comm.rank() + 1) % comm.size()].push_back(inner);
    EXPECT_THROW(plan_ghosts(comm, here, wrong), std::runtime_error);
  }
}

TEST(Sums, AreAddedInRankOrderWithTheSameBitsEverywhere) {
  const Comm comm;
  // Values whose sum depends on the order of addition.
  const double mine[2] = {comm.rank() == 0 ? 1e16 : 1.0, comm.rank() % 2 ? -0.1 : 0.3};
  const std::vector<double> s = comm.sum_in_rank_order(mine);
  double expect0 = 0.0, expect1 = 0.0;
  for (int r = 0; r < comm.size(); ++r) {
    expect0 += r == 0 ? 1e16 : 1.0;
    expect1 += r % 2 ? -0.1 : 0.3;
  }
  EXPECT_EQ(s[0], expect0);
  EXPECT_EQ(s[1], expect1);
  // Every rank holds the same bits.
  const auto all = comm.all_gather(
      std::span(reinterpret_cast<const std::byte *>(s.data()), s.size() * sizeof(double)));
  for (const Bytes &b : all)
    EXPECT_EQ(std::memcmp(b.data(), all[0].data(), b.size()), 0);
}

} // namespace
} // namespace granlift::parallel

// Every rank runs every test; a failure on any rank fails the run (mpirun's exit status).
int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const int failed = RUN_ALL_TESTS();
  int any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any;
}
