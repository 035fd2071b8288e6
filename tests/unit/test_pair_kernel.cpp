// The pair pass: its AVX-512 build gives the same bits as the baseline build (ARCHITECTURE.md,
// "Determinism": same IEEE operations lane by lane, no FMA contraction); the blocks of the list
// let the pass run in parallel without two threads writing one grain; every pair reaches both
// of its grains.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include "granlift/forces/pair_forces_kernel.hpp"
#include "granlift/neighbor/cell_list.hpp"
#include "granlift/neighbor/contact_history.hpp"

namespace granlift {
namespace {

// A dense random cloud with random velocities and spins, its pair list and non-zero springs.
// With `two_kinds`, every third grain is larger and heavier. `long_x` stretches the box (and
// the number of grains) threefold along x, the slowest axis of the cell order: more blocks,
// and the pairs across its periodic boundary (deferred) a smaller share.
struct Cloud {
  Box box;
  Particles p;
  PairList list;
  SpeciesTable table;

  // `layered`: the second kind only in the top quarter of the box (as a lid), so that most
  // groups of eight pairs are of one species pair and some of two.
  // `mu_r`: the material's rolling resistance (with random rolling springs).
  double mu_r;
  Cloud(bool two_kinds, bool sorted, bool long_x = false, bool layered = false, double mu_r_ = 0)
      : mu_r(mu_r_) {
    for (int a = 0; a < 3; ++a)
      box.hi[a] = 0.012;
    if (long_x)
      box.hi[0] = 0.036;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> pos(0.0, 0.012), vel(-0.1, 0.1), spin(-50, 50);
    std::uniform_real_distribution<double> pos_x(0.0, box.hi[0]);
    for (int k = 0; k < (long_x ? 4500 : 1500); ++k) {
      const double x[3] = {pos_x(rng), pos(rng), pos(rng)}, v[3] = {vel(rng), vel(rng), vel(rng)},
                   w[3] = {spin(rng), spin(rng), spin(rng)};
      const bool big = two_kinds && (layered ? x[2] > 0.009 : k % 3 == 0);
      p.push_back(k, x, v, w, big ? 1.8e-3 : 1.5e-3, big ? 4000 : 2500);
    }
    table = assign_species(p, material());
    const CellGrid grid = CellGrid::make(box, 2.1e-3);
    CellList cells;
    cells.build(grid, p.x.data(), p.y.data(), p.z.data(), p.size());
    if (sorted) {
      p.permute(cells.order);
      cells.build(grid, p.x.data(), p.y.data(), p.z.data(), p.size());
    }
    list.build(box, grid, cells, p.x.data(), p.y.data(), p.z.data(), p.radius.data(), p.size(),
               1.5e-4);
    // As many segments as the blocks allow (a build gives one per thread): the passes below
    // run them on any number of threads.
    list.reschedule(128, kMaxSegments);
    std::uniform_real_distribution<double> spring(-2e-5, 2e-5);
    for (std::size_t q = 0; q < list.size(); ++q)
      list.contacts.hx[q] = spring(rng), list.contacts.hy[q] = spring(rng),
      list.contacts.hz[q] = spring(rng);
    if (mu_r > 0)
      for (std::size_t q = 0; q < list.size(); ++q)
        list.contacts.ux[q] = spring(rng), list.contacts.uy[q] = spring(rng),
        list.contacts.uz[q] = spring(rng);
  }
  Material material() const {
    Material m;
    m.rolling_friction = mu_r;
    return m;
  }
  UniformCoefficients uniform() const {
    return {table.grain[0], table.wall[0], false, mu_r > 0};
  }
  SpeciesCoefficients species() const {
    return {table.grain.data(), table.wall.data(), p.species.data(), table.count(), false,
            mu_r > 0};
  }
  PairwiseCoefficients pairwise() const {
    return {material(), p.radius.data(), p.inv_mass.data()};
  }
};

// Whether a and b hold the same bytes: unlike ==, +0 and -0 differ (and a NaN equals itself).
template <class T> bool same_bytes(const T &a, const T &b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// Signed zeros where the law meets them: a third of the springs +0, a third -0, and every
// fourth grain at rest, so that contacts with a zero spring and a zero relative velocity give
// tangential forces of -(kt 0 + gt 0) in both builds.
void put_signed_zeros(Cloud &c) {
  for (std::size_t q = 0; q < c.list.size(); ++q) {
    if (q % 3 == 2)
      continue;
    const double zero = q % 3 == 0 ? 0.0 : -0.0;
    c.list.contacts.hx[q] = c.list.contacts.hy[q] = c.list.contacts.hz[q] = zero;
  }
  for (std::size_t i = 0; i < c.p.size(); i += 4)
    c.p.vx[i] = c.p.vy[i] = c.p.vz[i] = c.p.wx[i] = c.p.wy[i] = c.p.wz[i] = 0.0;
}

template <class Coef> void expect_same_bits(const Cloud &cloud, const Coef &coef) {
  PairList base = cloud.list, fast = cloud.list;
  std::int64_t touching = 0;
  for (int step = 0; step < 3; ++step) {
    touching = compute_pair_forces(cloud.p, base, coef, 1e-5, 0, base.size());
    EXPECT_EQ(detail::pair_range_avx512(cloud.p, fast, coef, 1e-5, 0, fast.size()), touching);
  }
  ASSERT_GT(touching, 1000);
  if (coef.rolling) // the rolling part is computed
    ASSERT_GT(std::count_if(base.contacts.mr_x.begin(), base.contacts.mr_x.end(),
                            [](double m) { return m != 0.0; }),
              1000);
  std::size_t differ = 0;
  for (std::size_t q = 0; q < base.size(); ++q)
    for_each_field_pair(base.contacts, fast.contacts,
                        [&](const FieldInfo &f, const auto &b, const auto &a) {
                          if (!same_bytes(b[q], a[q]) && differ++ < 5)
                            ADD_FAILURE() << "pair " << q << ", " << f.name << ": " << b[q]
                                          << " against " << a[q];
                        });
  EXPECT_EQ(differ, 0u);
}

// The paper's model, and with a rolling resistance (its springs and torques too).
class PairKernel : public ::testing::TestWithParam<double> {};

TEST_P(PairKernel, Avx512BuildMatchesBaselineBitwise) {
  if (!pair_forces_use_avx512())
    GTEST_SKIP() << "no AVX-512 on this machine: one build only";
  const double mu_r = GetParam();
  const Cloud one(false, true, false, false, mu_r);
  expect_same_bits(one, one.uniform());
  const Cloud two(true, true, false, false, mu_r);
  ASSERT_EQ(two.table.count(), 2);
  expect_same_bits(two, two.species());
  expect_same_bits(two, two.pairwise());
  // Groups of eight pairs of one species pair take the coefficients by broadcast, the others by
  // gathers: both kinds of group must be there.
  const Cloud lid(true, true, false, true, mu_r);
  ASSERT_EQ(lid.table.count(), 2);
  std::size_t one_kind = 0, mixed = 0;
  const auto kind = [&](std::size_t q) {
    return lid.p.species[lid.list.topo.i[q]] * 2 + lid.p.species[lid.list.topo.j[q]];
  };
  for (std::size_t q = 0; q + 8 <= lid.list.size(); q += 8) {
    bool same = true;
    for (std::size_t l = 1; l < 8; ++l)
      same &= kind(q + l) == kind(q);
    ++(same ? one_kind : mixed);
  }
  EXPECT_GT(one_kind, 100u);
  EXPECT_GT(mixed, 100u);
  expect_same_bits(lid, lid.species());
}

// The linear law's coefficients on lanes: from the species table, and per pair from the
// grains' radii and masses (a polydisperse bed's), with and without a rolling resistance.
TEST(PairKernelLaws, LinearLawOnLanesMatchesBaselineBitwise) {
  if (!pair_forces_use_avx512())
    GTEST_SKIP() << "no AVX-512 on this machine: one build only";
  for (const double mu_r : {0.0, 0.1}) {
    Cloud c(true, true, false, false, mu_r);
    Material m = c.material();
    m.law = ContactLaw::linear;
    m.contact_time = 3e-4;
    c.table = assign_species(c.p, m);
    expect_same_bits(c, SpeciesCoefficients{c.table.grain.data(), c.table.wall.data(),
                                            c.p.species.data(), c.table.count(), true, mu_r > 0});
    const PairwiseCoefficients pairwise(m, c.p.radius.data(), c.p.inv_mass.data());
    ASSERT_TRUE(pairwise.linear);
    expect_same_bits(c, pairwise);
  }
}

TEST(PairKernelZeros, Avx512BuildKeepsTheSignOfZero) {
  if (!pair_forces_use_avx512())
    GTEST_SKIP() << "no AVX-512 on this machine: one build only";
  Cloud c(false, true);
  put_signed_zeros(c);
  const UniformCoefficients coef{c.table.grain[0], c.table.wall[0]};
  PairList base = c.list;
  compute_pair_forces(c.p, base, coef, 1e-5, 0, base.size());
  std::size_t negative_zero = 0; // the case this test is for must occur
  for (std::size_t q = 0; q < base.size(); ++q)
    for (const double v : {base.contacts.hx[q], base.contacts.nft_x[q], base.contacts.nft_y[q]})
      negative_zero += v == 0.0 && std::signbit(v);
  EXPECT_GT(negative_zero, 10u);
  expect_same_bits(c, coef);
}

TEST_P(PairKernel, Avx512PassMatchesBaselineBitwise) {
  if (!pair_forces_use_avx512())
    GTEST_SKIP() << "no AVX-512 on this machine: one build only";
  const Cloud c(true, true, true, false, GetParam());
  const SpeciesCoefficients coef = c.species();
  Particles pb = c.p, pf = c.p;
  PairList lb = c.list, lf = c.list;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> start(-1e-3, 1e-3);
  // Each block's loads start from random body forces (the same for both builds).
  std::vector<GrainLoad> initial(pb.size()), load_b;
  ForceScratch fast;
  const auto hooks = [&](std::vector<GrainLoad> &load) {
    return BlockHooks{[&](std::size_t i0, std::size_t i1, std::size_t) {
      for (std::size_t i = i0; i < i1; ++i)
        load[i] = initial[i];
    }};
  };
  for (int step = 0; step < 3; ++step) {
    for (std::size_t i = 0; i < pb.size(); ++i)
      for (int a = 0; a < 3; ++a)
        initial[i].f[a] = initial[i].t[a] = start(rng);
    fast.keep_pair_forces = step != 1; // the forces on the grains do not depend on it
    const std::int64_t touching =
        detail::pair_forces_baseline(pb, lb, coef, 1e-5, load_b, hooks(load_b));
    EXPECT_EQ(detail::pair_forces_avx512(pf, lf, coef, 1e-5, fast, hooks(fast.load)), touching);
    publish_loads(pb, load_b);
    publish_loads(pf, fast.load);
    for (std::size_t i = 0; i < pb.size(); ++i)
      for (auto member : {&Particles::fx, &Particles::fy, &Particles::fz, &Particles::tx,
                          &Particles::ty, &Particles::tz})
        ASSERT_TRUE(same_bytes((pb.*member)[i], (pf.*member)[i]))
            << "grain " << i << " step " << step << ": " << (pb.*member)[i] << " against "
            << (pf.*member)[i];
  }
}

INSTANTIATE_TEST_SUITE_P(Models, PairKernel, ::testing::Values(0.0, 0.1),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return info.param == 0.0 ? std::string("PaperModel")
                                                    : std::string("RollingResistance");
                         });

// Blocks: the pairs of block k name only rows of blocks k and k+1 (or are deferred). Segments:
// runs of at least two blocks, so that neither the segments' inner blocks (run in parallel) nor
// their last blocks (run once the next segment's first block has, which may be another
// thread's) ever write one grain from two threads.
TEST(PairList, BlocksAndSegmentsNeverLetTwoThreadsWriteOneGrain) {
  for (auto [sorted, long_x] : {std::pair{true, false}, {false, false}, {true, true}}) {
    const Cloud c(false, sorted, long_x);
    const auto &b = c.list.schedule.blocks;
    const std::size_t n = c.p.size();
    ASSERT_GE(b.size(), 2u);
    EXPECT_EQ(b.front(), 0u);
    EXPECT_EQ(b.back(), n);
    for (std::size_t k = 0; k + 1 < b.size(); ++k) {
      ASSERT_LT(b[k], b[k + 1]);
      const std::size_t hi = k + 2 < b.size() ? b[k + 2] : n;
      for (std::uint32_t q = c.list.topo.offset[b[k]]; q < c.list.topo.offset[b[k + 1]]; ++q) {
        const bool outside = c.list.topo.j[q] < b[k] || c.list.topo.j[q] >= hi;
        const bool listed =
            std::binary_search(c.list.schedule.deferred.begin(), c.list.schedule.deferred.end(), q);
        ASSERT_EQ(outside, listed) << "block " << k << " pair " << q;
      }
    }
    ASSERT_TRUE(std::is_sorted(c.list.schedule.deferred.begin(), c.list.schedule.deferred.end()));
    const auto &seg = c.list.schedule.segments;
    ASSERT_GE(seg.size(), 2u);
    EXPECT_LE(seg.size() - 1, kMaxSegments);
    EXPECT_EQ(seg.front(), 0u);
    EXPECT_EQ(seg.back(), b.size() - 1);
    for (std::size_t s = 0; s + 1 < seg.size(); ++s)
      if (seg.size() > 2)
        ASSERT_GE(seg[s + 1] - seg[s], 2u) << "segment " << s;
    // Sorted by cell, the list splits into enough blocks for two threads and more, and the
    // deferred pairs are exactly those across the periodic boundary of x, the slowest axis
    // (image code (kx + 1) + 3 (ky + 1) with kx != 0).
    if (sorted) {
      EXPECT_GE(b.size(), 5u);
      EXPECT_GE(c.list.schedule.segments.size(), 3u)
          << "two segments or more: work for two threads";
      for (std::uint32_t q = 0; q < c.list.size(); ++q)
        ASSERT_EQ(c.list.topo.image[q] % 3 != 1,
                  std::binary_search(c.list.schedule.deferred.begin(),
                                     c.list.schedule.deferred.end(), q))
            << "pair " << q;
      EXPECT_GT(c.list.schedule.deferred.size(), 0u);
    }
    // A block waits for the blocks holding a deferred pair's j exactly when one of its pairs
    // names a row of them.
    const auto in_deferred_block = [&](std::uint32_t row) {
      const std::size_t k = std::size_t(std::upper_bound(b.begin(), b.end(), row) - b.begin()) - 1;
      return std::binary_search(c.list.schedule.deferred_blocks.begin(),
                                c.list.schedule.deferred_blocks.end(), std::uint32_t(k));
    };
    ASSERT_EQ(c.list.schedule.reads_deferred_j.size(), b.size() - 1);
    std::size_t waiting = 0;
    for (std::size_t k = 0; k + 1 < b.size(); ++k) {
      bool reads = false;
      for (std::uint32_t q = c.list.topo.offset[b[k]]; q < c.list.topo.offset[b[k + 1]]; ++q)
        reads |= in_deferred_block(c.list.topo.i[q]) || in_deferred_block(c.list.topo.j[q]);
      ASSERT_EQ(bool(c.list.schedule.reads_deferred_j[k]), reads) << "block " << k;
      waiting += reads;
    }
    if (long_x)
      EXPECT_GT(waiting, c.list.schedule.deferred_blocks.size()) << "their own and others";
  }
}

// The list holds every pair closer than r_i + r_j + skin (nearest periodic image) once, with
// the image that gives its separation, and no other pair; on 1 and 2 threads the same list.
TEST(PairList, HoldsExactlyThePairsWithinTheSkinWhateverTheThreads) {
  const Cloud c(true, true);
  const double skin = 1.5e-4, lx = c.box.length(0), ly = c.box.length(1);
  std::vector<std::vector<std::uint32_t>> expected(c.p.size());
  std::size_t want = 0;
  for (std::size_t i = 0; i < c.p.size(); ++i)
    for (std::size_t j = i + 1; j < c.p.size(); ++j) {
      double dx = c.p.x[i] - c.p.x[j], dy = c.p.y[i] - c.p.y[j];
      const double dz = c.p.z[i] - c.p.z[j];
      dx -= lx * std::round(dx / lx);
      dy -= ly * std::round(dy / ly);
      const double cut = c.p.radius[i] + c.p.radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        expected[i].push_back(std::uint32_t(j)), ++want;
    }
  ASSERT_GT(want, 3000u);
  ASSERT_EQ(c.list.size(), want);
  std::vector<std::vector<std::uint32_t>> listed(c.p.size());
  for (std::size_t i = 0; i < c.p.size(); ++i)
    for (std::uint32_t q = c.list.topo.offset[i]; q < c.list.topo.offset[i + 1]; ++q) {
      ASSERT_EQ(c.list.topo.i[q], i) << "pair " << q;
      const std::uint32_t j = c.list.topo.j[q];
      const double dx = c.p.x[i] - c.p.x[j] + c.list.topo.shift_x[c.list.topo.image[q]];
      const double dy = c.p.y[i] - c.p.y[j] + c.list.topo.shift_y[c.list.topo.image[q]];
      const double dz = c.p.z[i] - c.p.z[j];
      const double cut = c.p.radius[i] + c.p.radius[j] + skin;
      ASSERT_LT(dx * dx + dy * dy + dz * dz, cut * cut) << "pair " << q;
      listed[std::min<std::size_t>(i, j)].push_back(std::uint32_t(std::max<std::size_t>(i, j)));
    }
  for (std::size_t i = 0; i < c.p.size(); ++i) {
    std::sort(listed[i].begin(), listed[i].end());
    ASSERT_EQ(listed[i], expected[i]) << "grain " << i;
  }
  const CellGrid grid = CellGrid::make(c.box, 2.1e-3);
  CellList cells;
  cells.build(grid, c.p.x.data(), c.p.y.data(), c.p.z.data(), c.p.size());
  for (int threads : {1, 2}) {
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
    PairList again;
    again.build(c.box, grid, cells, c.p.x.data(), c.p.y.data(), c.p.z.data(), c.p.radius.data(),
                c.p.size(), skin);
    omp_set_num_threads(before);
    EXPECT_EQ(again.topo.offset, c.list.topo.offset);
    EXPECT_EQ(again.topo.j, c.list.topo.j);
    EXPECT_EQ(again.topo.image, c.list.topo.image);
  }
}

// A rebuild of the same grains carries the springs by rows (save/restore_row_springs) exactly
// as by id keys (save/restore_history): after the grains moved, were re-sorted and listed anew,
// including the pairs now listed the other way round, the pairs new to the list and those whose
// spring was zero.
// A spring's key names its two grains, the smaller id first, up to the largest id a grain can
// have (2^32 - 1: particle_csv refuses larger).
TEST(PairList, ASpringKeyGivesBackItsTwoIds) {
  using Ids = std::pair<std::int64_t, std::int64_t>;
  EXPECT_EQ(ids_of_key(pair_key(7, 3)), Ids(3, 7));
  EXPECT_EQ(ids_of_key(pair_key(3, 7)), Ids(3, 7));
  EXPECT_EQ(ids_of_key(pair_key(0, 0xffffffffLL)), Ids(0, 0xffffffffLL));
  EXPECT_EQ(ids_of_key(pair_key(0xfffffffeLL, 0xffffffffLL)), Ids(0xfffffffeLL, 0xffffffffLL));
}

TEST(PairList, SpringsCarriedByRowsAreThoseCarriedByIds) {
  Cloud c(false, false, false, false, 0.1); // tangential and rolling springs (a third rolling only)
  for (std::size_t q = 0; q < c.list.size(); q += 3)
    c.list.contacts.hx[q] = c.list.contacts.hy[q] = c.list.contacts.hz[q] = 0.0;
  const std::vector<HistoryEntry> by_id = save_history(c.list, c.p.id.data());
  const RowSprings by_row = save_row_springs(c.list);
  ASSERT_EQ(by_row.row.size(), by_id.size());
  // Move the grains by up to a skin, then sort them by cell, as a rebuild does.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> move(-1.5e-4, 1.5e-4);
  for (std::size_t i = 0; i < c.p.size(); ++i) {
    c.p.x[i] = c.box.wrap(0, c.p.x[i] + move(rng));
    c.p.y[i] = c.box.wrap(1, c.p.y[i] + move(rng));
    c.p.z[i] = std::clamp(c.p.z[i] + move(rng), 0.0, c.box.hi[2]);
  }
  const CellGrid grid = CellGrid::make(c.box, 2.1e-3);
  CellList cells;
  cells.build(grid, c.p.x.data(), c.p.y.data(), c.p.z.data(), c.p.size());
  std::vector<std::uint32_t> new_row(c.p.size());
  for (std::size_t k = 0; k < c.p.size(); ++k)
    new_row[cells.order[k]] = std::uint32_t(k);
  c.p.permute(cells.order);
  cells.build(grid, c.p.x.data(), c.p.y.data(), c.p.z.data(), c.p.size());
  PairList ids, rows;
  for (PairList *l : {&ids, &rows})
    l->build(c.box, grid, cells, c.p.x.data(), c.p.y.data(), c.p.z.data(), c.p.radius.data(),
             c.p.size(), 1.5e-4);
  restore_history(ids, c.p.id.data(), by_id);
  restore_row_springs(rows, by_row, new_row.data());
  // The saved pairs as (row, partner) in the old rows, which are the cloud's ids.
  std::vector<std::uint64_t> saved_as;
  for (std::size_t e = 0; e < by_row.row.size(); ++e)
    saved_as.push_back(std::uint64_t(by_row.row[e]) << 32 | by_row.partner[e]);
  std::sort(saved_as.begin(), saved_as.end());
  std::size_t carried = 0, flipped = 0;
  for (std::size_t q = 0; q < ids.size(); ++q) {
    ASSERT_EQ(rows.contacts.hx[q], ids.contacts.hx[q]) << "pair " << q;
    ASSERT_EQ(rows.contacts.hy[q], ids.contacts.hy[q]) << "pair " << q;
    ASSERT_EQ(rows.contacts.hz[q], ids.contacts.hz[q]) << "pair " << q;
    for (const auto u : {&ContactState::ux, &ContactState::uy, &ContactState::uz})
      ASSERT_EQ((rows.contacts.*u)[q], (ids.contacts.*u)[q]) << "rolling, pair " << q;
    if (ids.contacts.hx[q] != 0.0) {
      ++carried;
      // Listed the other way round from before: the old row of j was the pair's row.
      const auto old_i = std::uint64_t(c.p.id[ids.topo.i[q]]),
                 old_j = std::uint64_t(c.p.id[ids.topo.j[q]]);
      flipped += std::binary_search(saved_as.begin(), saved_as.end(), old_j << 32 | old_i);
    }
  }
  EXPECT_GT(carried, by_id.size() / 2) << "most springs are carried";
  EXPECT_LT(carried, ids.size()) << "some pairs are new or had no spring";
  EXPECT_GT(flipped, 100u) << "some pairs are listed the other way round";
}

TEST(PairForces, EveryPairActsOnBothGrainsWhateverTheThreads) {
  for (bool long_x : {false, true}) {
    Cloud c(true, true, long_x);
    if (long_x) {
      // Besides the pairs across the periodic boundary, one pair of the first block reaching
      // far ahead (to a row the pass reaches late): deferred too, its j must be started first.
      c.list.topo.j[c.list.topo.offset[5]] = std::uint32_t(c.p.size() * 3 / 4);
      c.list.reschedule(128, kMaxSegments);
    }
    const SpeciesCoefficients coef{c.table.grain.data(), c.table.wall.data(), c.p.species.data(),
                                   c.table.count()};
    std::vector<Particles> results;
    // With `slow_first` over the long box, thread 0 holds on at the first of its own blocks it
    // starts until the other thread has started one of thread 0's own segments (at most 10 s):
    // that one, done with its own, must take the rest of thread 0's from the back. (Thread 0
    // owns four segments there, and the blocks before its first start are at most those of
    // two: it stops with segments left to take. Over the short box it owns one segment, which
    // it has taken: nothing would be left to take.)
    // With `slow_early`, thread 0 sleeps 0.1 s before it starts the blocks holding a deferred
    // pair's j: the other thread reaches the blocks that read them first, and must wait.
    struct Case {
      int threads;
      bool slow_first, slow_early;
    };
    for (auto [threads, slow_first, slow_early] :
         {Case{1, false, false}, Case{2, false, false}, Case{3, false, false},
          Case{8, false, false}, Case{16, false, false}, Case{2, true, false},
          Case{2, false, true}}) {
      omp_set_num_threads(threads);
      Particles p = c.p;
      PairList list = c.list;
      ForceScratch scratch;
      // Every row is started once before any pair reaches it, and finished once all its pairs
      // are in: the last finish sees the final load; only blocks holding the j of a deferred
      // pair (added after the blocks) are finished twice.
      std::vector<int> started(p.size(), 0), finished(p.size(), 0);
      std::vector<GrainLoad> at_finish(p.size());
      // When each row was started and each row first finished, in one sequence over threads.
      std::atomic<int> clock{0};
      std::vector<int> started_at(p.size(), -1), first_finished_at(p.size(), -1);
      // Thread 0's own segments are the first 1/threads of them.
      const std::size_t ns = list.schedule.segments.size() - 1;
      const std::uint32_t own_end =
          list.schedule.blocks[list.schedule.segments[ns / std::size_t(threads)]];
      std::vector<int> started_by(p.size(), -1);
      std::atomic<bool> taken{false};
      bool held = false, held_early = false;
      const std::int64_t touching = pair_forces(
          p, list, coef, 1e-5, scratch,
          BlockHooks{[&](std::size_t i0, std::size_t i1, std::size_t block) {
                       const int me = omp_get_thread_num();
                       if (me > 0 && i0 < own_end)
                         taken = true;
                       // Not at a block holding a deferred pair's j: thread 0 starts those
                       // first, and the others wait for them.
                       const bool early = std::binary_search(list.schedule.deferred_blocks.begin(),
                                                             list.schedule.deferred_blocks.end(),
                                                             std::uint32_t(block));
                       if (slow_early && omp_in_parallel() && me == 0 && !held_early && early) {
                         held_early = true;
                         std::this_thread::sleep_for(std::chrono::milliseconds(100));
                       }
                       if (slow_first && long_x && omp_in_parallel() && me == 0 && !held &&
                           !early) {
                         held = true;
                         const auto until =
                             std::chrono::steady_clock::now() + std::chrono::seconds(10);
                         while (!taken && std::chrono::steady_clock::now() < until)
                           std::this_thread::yield();
                       }
                       const int now = clock++;
                       std::fill(started_by.begin() + i0, started_by.begin() + i1, me);
                       for (std::size_t i = i0; i < i1; ++i) {
                         scratch.load[i] = {}; // no bodies, no gravity
                         ++started[i];
                         started_at[i] = now;
                       }
                     },
                     [&](std::size_t i0, std::size_t i1, std::size_t) {
                       const int now = clock++;
                       for (std::size_t i = i0; i < i1; ++i) {
                         at_finish[i] = scratch.load[i];
                         if (finished[i]++ == 0)
                           first_finished_at[i] = now;
                       }
                     }});
      // A pair is computed between its row's start and first finish: the other grain's rows
      // were started before that finish (for a deferred pair's j, by thread 0 first).
      for (std::size_t q = 0; q < list.size(); ++q)
        ASSERT_LT(started_at[list.topo.j[q]], first_finished_at[list.topo.i[q]])
            << "pair " << q << ": row " << list.topo.j[q] << " started after row " << list.topo.i[q]
            << " was finished";
      const auto &b = list.schedule.blocks;
      std::vector<int> expected(p.size(), 1);
      for (std::uint32_t q : list.schedule.deferred) {
        const std::size_t k =
            std::size_t(std::upper_bound(b.begin(), b.end(), list.topo.j[q]) - b.begin()) - 1;
        std::fill(expected.begin() + b[k], expected.begin() + b[k + 1], 2);
      }
      EXPECT_FALSE(list.schedule.deferred.empty()) << "x slowest: its periodic face's pairs";
      if (long_x)
        ASSERT_GE(ns, 6u) << "enough segments for the others to take some of thread 0's";
      if (slow_first && long_x)
        EXPECT_GT(std::count_if(started_by.begin(), started_by.begin() + own_end,
                                [](int t) { return t > 0; }),
                  0)
            << "no segment of thread 0 was taken by another thread";
      for (std::size_t i = 0; i < p.size(); ++i) {
        ASSERT_EQ(started[i], 1) << "row " << i;
        ASSERT_EQ(finished[i], expected[i]) << "row " << i;
        for (int a = 0; a < 3; ++a) {
          ASSERT_EQ(at_finish[i].f[a], scratch.load[i].f[a]) << "row " << i << " finished early";
          ASSERT_EQ(at_finish[i].t[a], scratch.load[i].t[a]) << "row " << i << " finished early";
        }
      }
      publish_loads(p, scratch.load);
      EXPECT_GT(touching, 1000);
      // The same sums, pair by pair in list order.
      std::vector<double> f[6];
      for (auto &a : f)
        a.assign(p.size(), 0.0);
      for (std::size_t q = 0; q < list.size(); ++q) {
        const std::uint32_t i = list.topo.i[q], j = list.topo.j[q];
        const double pf[3] = {list.contacts.fx[q], list.contacts.fy[q], list.contacts.fz[q]};
        const double pc[3] = {list.contacts.nft_x[q], list.contacts.nft_y[q],
                              list.contacts.nft_z[q]};
        for (int a = 0; a < 3; ++a) {
          f[a][i] += pf[a];
          f[a][j] -= pf[a];
          f[3 + a][i] -= p.radius[i] * pc[a];
          f[3 + a][j] -= p.radius[j] * pc[a];
        }
      }
      double scale = 0;
      for (double v : f[2])
        scale = std::max(scale, std::abs(v));
      ASSERT_GT(scale, 0.0);
      const std::vector<double> *got[6] = {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz};
      for (int a = 0; a < 6; ++a)
        for (std::size_t i = 0; i < p.size(); ++i)
          ASSERT_NEAR((*got[a])[i], f[a][i], 1e-12 * scale * (a < 3 ? 1.0 : 1e-3))
              << "component " << a << " grain " << i;
      results.push_back(p);
    }
    omp_set_num_threads(1);
    for (std::size_t r = 1; r < results.size(); ++r)
      for (std::size_t i = 0; i < c.p.size(); ++i) {
        ASSERT_EQ(results[r].fx[i], results[0].fx[i]);
        ASSERT_EQ(results[r].tz[i], results[0].tz[i]);
      }
  }
}

// Each grain receives its pair forces in list order whatever the segments and the threads:
// the same bits with the schedule's segments, with one segment (the blocks run in order by one
// thread) and with the most segments the blocks allow, on 1, 2 and 3 threads. (So the number
// of segments may follow the machine; and ranks holding part of the list can sum in the same
// order: docs/mpi.md.)
TEST(PairForces, EachGrainSumsItsPairsInListOrderWhateverTheSegments) {
  const Cloud c(true, true, true);
  const SpeciesCoefficients coef{c.table.grain.data(), c.table.wall.data(), c.p.species.data(),
                                 c.table.count()};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> start(-1e-3, 1e-3);
  std::vector<GrainLoad> initial(c.p.size());
  for (GrainLoad &l : initial)
    for (int a = 0; a < 3; ++a)
      l.f[a] = l.t[a] = start(rng);
  const std::size_t nb = c.list.schedule.block_count();
  ASSERT_GE(c.list.schedule.segments.size(), 4u) << "the long box has several segments";
  ASSERT_GT(c.list.schedule.deferred.size(), 0u);
  std::vector<std::vector<std::uint32_t>> layouts = {c.list.schedule.segments, {0, std::uint32_t(nb)}};
  std::vector<std::uint32_t> most = {0}; // segments of two blocks (a last one of three if odd)
  for (std::uint32_t k = 2; k + 2 <= nb && most.size() <= kMaxSegments - 1; k += 2)
    most.push_back(k);
  most.push_back(std::uint32_t(nb));
  layouts.push_back(most);
  Particles reference;
  for (const auto &segments : layouts)
    for (int threads : {1, 2, 3}) {
      omp_set_num_threads(threads);
      Particles p = c.p;
      PairList list = c.list;
      list.schedule.segments = segments;
      ForceScratch scratch;
      scratch.keep_pair_forces = threads != 2; // the loads do not depend on it
      const BlockHooks hooks{[&](std::size_t i0, std::size_t i1, std::size_t) {
        for (std::size_t i = i0; i < i1; ++i)
          scratch.load[i] = initial[i];
      }};
      pair_forces(p, list, coef, 1e-5, scratch, hooks);
      publish_loads(p, scratch.load);
      if (reference.size() == 0) {
        reference = p;
        continue;
      }
      for (std::size_t i = 0; i < p.size(); ++i)
        for (auto member : {&Particles::fx, &Particles::fy, &Particles::fz, &Particles::tx,
                            &Particles::ty, &Particles::tz})
          ASSERT_TRUE(same_bytes((p.*member)[i], (reference.*member)[i]))
              << "grain " << i << " with " << segments.size() - 1 << " segments on " << threads
              << " threads: " << (p.*member)[i] << " against " << (reference.*member)[i];
    }
  omp_set_num_threads(1);
}

} // namespace
} // namespace granlift
