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

namespace granlift::parallel {
namespace {

constexpr double kLx = 0.05, kLy = 0.01, kLz = 0.02;
constexpr int kColumns = 12; // cell columns along x

// The same grains on every rank (a fixed seed), anywhere in the box, some outside it along x
// (a drift past the periodic face before the wrap).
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

Slabs slabs_for(const Comm &comm) {
  return Slabs::make(make_box(kLx, kLy, kLz), kColumns, comm.size());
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

// Grains `all` dealt out and migrated to their owners (no body histories, no springs).
Particles on_owners(const Comm &comm, const Slabs &slabs, const Particles &all) {
  Particles mine = dealt(comm, all);
  std::vector<BodyHistory> none;
  std::vector<HistoryEntry> springs;
  migrate(comm, slabs, mine, none, springs);
  return mine;
}

TEST(Slabs, EachRankOwnsWholeCellColumnsAndEveryX) {
  const Comm comm;
  const Slabs s = slabs_for(comm);
  ASSERT_EQ(s.ranks(), comm.size());
  const double column = kLx / kColumns;
  for (int r = 0; r < s.ranks(); ++r) {
    const double columns = (s.edge[r + 1] - s.edge[r]) / column;
    EXPECT_NEAR(columns, std::round(columns), 1e-9) << "slab " << r;
    EXPECT_GE(std::round(columns), 1.0);
    EXPECT_EQ(s.owner(0.5 * (s.edge[r] + s.edge[r + 1])), r);
    EXPECT_EQ(s.distance(s.edge[r], r), 0.0);
  }
  EXPECT_EQ(s.owner(-1e-12), s.ranks() - 1); // wrapped
  EXPECT_EQ(s.owner(kLx), 0);
  // The periodic distance: x = Lx - 1e-4 lies 1e-4 from slab 0, across the periodic face.
  EXPECT_NEAR(s.distance(kLx - 1e-4, 0), 1e-4, 1e-12);
  EXPECT_THROW(Slabs::make(make_box(kLx, kLy, kLz), 1, 2), std::invalid_argument);
}

TEST(Migration, EachGrainReachesItsOwnerWithEveryFieldBitForBit) {
  const Comm comm;
  const Slabs slabs = slabs_for(comm);
  const Particles all = all_grains(600);
  Particles mine = dealt(comm, all);
  std::vector<BodyHistory> bodies = histories_of(mine, 3);
  std::vector<HistoryEntry> springs;
  const MigrationCount n = migrate(comm, slabs, mine, bodies, springs);
  EXPECT_GT(n.sent, 0u);
  for (std::size_t i = 0; i < mine.size(); ++i)
    ASSERT_EQ(slabs.owner(mine.x[i]), comm.rank()) << "grain " << mine.id[i];
  // Every grain once, over all ranks, unchanged.
  const Particles back = gathered(comm, mine);
  EXPECT_EQ(back.size(), all.size());
  EXPECT_EQ(by_id(back), by_id(all));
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
  const MigrationCount again = migrate(comm, slabs, mine, bodies, springs);
  EXPECT_EQ(again.sent + again.received, 0u);
}

TEST(Migration, KeptGrainsKeepTheirOrderAndArrivalsComeInRankOrder) {
  const Comm comm;
  const Slabs slabs = slabs_for(comm);
  const Particles all = all_grains(300);
  Particles mine = dealt(comm, all);
  const Particles before = mine;
  std::vector<BodyHistory> none;
  std::vector<HistoryEntry> springs;
  migrate(comm, slabs, mine, none, springs);
  // Expected: this rank's own grains in their order, then rank 0's, 1's, ... in theirs.
  std::vector<std::int64_t> expected;
  for (std::size_t i = 0; i < before.size(); ++i)
    if (slabs.owner(before.x[i]) == comm.rank())
      expected.push_back(before.id[i]);
  for (int r = 0; r < comm.size(); ++r)
    for (std::uint32_t k = 0; k < all.size(); ++k)
      if (r != comm.rank() && int(k % std::uint32_t(comm.size())) == r &&
          slabs.owner(all.x[k]) == comm.rank())
        expected.push_back(all.id[k]);
  EXPECT_EQ(mine.id, expected);
}

TEST(Migration, TheSpringsOfALeavingGrainGoWithIt) {
  const Comm comm;
  const Slabs slabs = slabs_for(comm);
  const Particles all = all_grains(200);
  Particles mine = dealt(comm, all);
  // A spring between each pair of consecutive grains this rank holds, valued by its key.
  std::vector<HistoryEntry> springs;
  for (std::size_t i = 0; i + 1 < mine.size(); ++i) {
    const std::uint64_t key = pair_key(mine.id[i], mine.id[i + 1]);
    springs.push_back({key, double(key % 1000), -1.0, 1e-9});
  }
  std::sort(springs.begin(), springs.end(),
            [](const HistoryEntry &a, const HistoryEntry &b) { return a.key < b.key; });
  const std::vector<HistoryEntry> before = springs;
  std::vector<BodyHistory> none;
  migrate(comm, slabs, mine, none, springs);
  EXPECT_TRUE(std::is_sorted(springs.begin(), springs.end(),
                             [](const HistoryEntry &a, const HistoryEntry &b) { return a.key < b.key; }));
  // Each grain here has every spring that named it anywhere before (each with its value).
  std::set<std::int64_t> here(mine.id.begin(), mine.id.end());
  std::map<std::uint64_t, double> now;
  for (const HistoryEntry &e : springs)
    now[e.key] = e.sx;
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
        EXPECT_EQ(now[e.key], e.sx);
      }
    }
}

TEST(Ghosts, AreExactlyTheOtherRanksGrainsWithinRangeOfTheSlab) {
  const Comm comm;
  const Slabs slabs = slabs_for(comm);
  const Particles all = all_grains(800);
  const Particles mine = on_owners(comm, slabs, all);
  const double range = 1.5 * kLx / kColumns;
  GhostPlan plan;
  const Particles g = ghosts(comm, slabs, mine, range, plan);
  // Expected: every grain of another rank within range of this slab, as it is there.
  std::map<std::int64_t, Bytes> expected;
  for (std::uint32_t k = 0; k < all.size(); ++k)
    if (slabs.owner(all.x[k]) != comm.rank() && slabs.distance(all.x[k], comm.rank()) < range)
      expected[all.id[k]] = row_of(all, k);
  EXPECT_EQ(by_id(g), expected);
  EXPECT_EQ(g.size(), expected.size()); // each once, even where one rank is both neighbours
  if (comm.size() > 1)
    EXPECT_GT(g.size(), 0u);
}

TEST(Ghosts, FollowTheirOwnersMotionBetweenRebuilds) {
  const Comm comm;
  const Slabs slabs = slabs_for(comm);
  Particles mine = on_owners(comm, slabs, all_grains(800));
  GhostPlan plan;
  Particles g = ghosts(comm, slabs, mine, 1.5 * kLx / kColumns, plan);
  const Particles made = g;
  // The owners move, spin and change speed (as steps do); forces change too, which ghosts
  // do not need.
  for (std::size_t i = 0; i < mine.size(); ++i) {
    mine.x[i] += 1e-5 * double(i % 7), mine.z[i] -= 2e-6, mine.vy[i] *= -1.5;
    mine.wz[i] += 3.0, mine.fx[i] = 42.0;
  }
  update_ghosts(comm, plan, mine, g);
  // Expected: each ghost as its owner now is, in motion; as it was made otherwise.
  const Particles everyone = gathered(comm, mine);
  std::map<std::int64_t, std::uint32_t> row_of_id;
  for (std::uint32_t k = 0; k < everyone.size(); ++k)
    row_of_id[everyone.id[k]] = k;
  ASSERT_EQ(g.size(), made.size());
  for (std::size_t k = 0; k < g.size(); ++k) {
    const std::uint32_t o = row_of_id.at(g.id[k]);
    for (auto member : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx,
                        &Particles::vy, &Particles::vz, &Particles::wx, &Particles::wy,
                        &Particles::wz})
      ASSERT_EQ((g.*member)[k], (everyone.*member)[o]) << "ghost " << g.id[k];
    EXPECT_EQ(g.fx[k], made.fx[k]);
    EXPECT_EQ(g.radius[k], made.radius[k]);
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
