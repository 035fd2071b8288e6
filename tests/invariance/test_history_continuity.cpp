// Tangential history survives rebuilds: a forced rebuild (spatial re-sort + new pair list) must
// not change the spring of a sheared, sticking contact nor the forces it produces (STYLE habit
// 4: history keyed by the id pair, physics.md §2 "δt accumulated since the contact began"). The
// reference is a twin simulation that never rebuilds; agreement is required to the bit.
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

using test::bitwise_equal;
using test::state_by_id;

// Where the two grains sit. A is kinematic (prescribed: sliding along +x at kShear, no spin).
// B is a lid grain: its x, y velocity imposed at kShear / 2, its spin held at zero, free along
// z, squeezed between A and a plane wall at rest. Both springs (A-B and B-wall) then grow as
// kShear t / 2, below the Coulomb limit for the whole run. Both grains start 1.5 um before a
// cell boundary in x (cells are 10 mm / 6 wide); A crosses it after 75 steps, B after 150,
// both during the rebuild phase.
enum class Layout {
  stacked,   // A below B, in different z cells: the lower cell owns the pair
  same_cell, // A below B in one z cell: when A moves into the next x cell, B's cell owns the
             // pair and a spatial sort puts B first; when B follows, they share a cell again
  inverted,  // A above B, B on a bottom wall: B is first once sorted (from construction on)
};

struct Case {
  Layout layout;
  bool spatial_sort;
  bool reversed_ids; // array holds id 7 at index 0 and id 3 at index 1
};

std::string layout_name(Layout l) {
  switch (l) {
  case Layout::stacked:
    return "stacked";
  case Layout::same_cell:
    return "same_cell";
  case Layout::inverted:
    return "inverted";
  }
  return "?";
}

constexpr double kShear = 2e-3;         // sliding speed of A [m/s]
constexpr double kOverlap = 2e-5;       // initial A-B overlap [m]
constexpr double kWallOverlap = 1.6e-5; // initial B-wall overlap [m] (about the same force)
constexpr double kCell = 0.01 / 6;      // cell width of the 10 mm box (range 1.65 mm)

struct Pair {
  SimulationSetup setup;
  Particles particles;
  std::int64_t a, b; // ids
};

Pair make_pair(const Case &c) {
  const Material mat;
  const double d = mat.diameter, r = 0.5 * d;
  Pair out;
  out.a = c.reversed_ids ? 7 : 3;
  out.b = c.reversed_ids ? 3 : 7;
  SimulationSetup &s = out.setup;
  s.box = test::make_box(0.01, 0.01, 0.01);
  s.gravity = {0, 0, 0};
  s.spatial_sort = c.spatial_sort;
  s.groups = {Group{}, test::kinematic_group(Motion::prescribed, kShear),
              test::kinematic_group(Motion::lid, 0.5 * kShear)};
  const double x = 3 * kCell - 1.5e-6, y = 5.5e-3;
  double za = 0, zb = 0;
  switch (c.layout) {
  case Layout::stacked:
    za = 2.5e-3;            // z cell 1
    zb = za + d - kOverlap; // z cell 2
    s.walls = {PlaneWall{zb + r - kWallOverlap, false}};
    break;
  case Layout::same_cell:
    za = kCell + 0.05e-3; // both in z cell 1
    zb = za + d - kOverlap;
    s.walls = {PlaneWall{zb + r - kWallOverlap, false}};
    break;
  case Layout::inverted:
    zb = 2.5e-3;
    za = zb + d - kOverlap;
    s.walls = {PlaneWall{zb - r + kWallOverlap, true}};
    break;
  }
  // Array order: A first, then B; with reversed ids A carries 7, B carries 3.
  test::add_grain(out.particles, out.a, {x, y, za}, {kShear, 0, 0}, {0, 0, 0}, 1);
  test::add_grain(out.particles, out.b, {x, y, zb}, {0.5 * kShear, 0, 0}, {0, 0, 0}, 2);
  return out;
}

// Overlap of a contact and the Coulomb limit of its spring, |s| = mu kn* δ / kt* (Fn = kn* δ^3/2,
// Ft = kt* δ^1/2 |s|, damping left out).
struct Limit {
  double overlap, spring_max;
};
Limit limit(const ContactCoefficients &c, double overlap) {
  return {overlap, c.mu * c.kn_star * overlap / c.kt_star};
}
Limit pair_limit(const Simulation &sim, std::int64_t a, std::int64_t b) {
  const Particles &p = sim.particles();
  const std::size_t i = sim.index_of(a), j = sim.index_of(b);
  const Box &box = sim.setup().box;
  const double dx = box.min_image(0, p.x[i] - p.x[j]), dy = box.min_image(1, p.y[i] - p.y[j]),
               dz = p.z[i] - p.z[j];
  return limit(table_one(sim.setup().material).grain_grain,
               p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz));
}
Limit wall_limit(const Simulation &sim, std::int64_t b) {
  const Particles &p = sim.particles();
  const std::size_t i = sim.index_of(b);
  const PlaneWall &w = sim.setup().walls.at(0);
  return limit(table_one(sim.setup().material).grain_wall,
               p.radius[i] - std::fabs(p.z[i] - w.height));
}

class ShearedPair : public ::testing::TestWithParam<Case> {};

TEST_P(ShearedPair, SpringAndForcesUnchangedByForcedRebuilds) {
  const Case c = GetParam();
  Pair setup = make_pair(c);
  Simulation ref(setup.setup, setup.particles); // never rebuilds
  Simulation reb(setup.setup, setup.particles); // rebuilt on demand
  const std::int64_t a = setup.a, b = setup.b;

  // Build up a spring well inside the sticking regime.
  constexpr int kLoad = 60, kRun = 200, kEvery = 3;
  ref.run(kLoad);
  reb.run(kLoad);
  const auto spring = reb.pair_history(a, b);
  const auto wall_spring = reb.body_history(0, b);
  ASSERT_TRUE(spring.has_value());
  const double loaded = 0.25 * kShear * reb.setup().dt * kLoad; // half of the expected
  const Limit lim = pair_limit(reb, a, b), wlim = wall_limit(reb, b);
  ASSERT_GT(lim.overlap, 0.0);
  ASSERT_GT(wlim.overlap, 0.0);
  ASSERT_GT(test::norm(*spring), loaded) << "spring not loaded";
  ASSERT_GT(test::norm(wall_spring), loaded) << "wall spring not loaded";
  ASSERT_LT(test::norm(*spring), 0.5 * lim.spring_max) << "contact near sliding";
  ASSERT_LT(test::norm(wall_spring), 0.5 * wlim.spring_max) << "wall contact near sliding";

  reb.rebuild();
  ASSERT_TRUE(reb.pair_history(a, b).has_value());
  EXPECT_TRUE(bitwise_equal(*reb.pair_history(a, b), *spring)) << "spring changed by rebuild";
  EXPECT_TRUE(bitwise_equal(*reb.pair_history(b, a), test::negated(*spring)))
      << "spring of b relative to a is not the opposite";
  EXPECT_TRUE(bitwise_equal(reb.body_history(0, b), wall_spring))
      << "wall spring changed by rebuild";
  if (c.layout == Layout::inverted && c.spatial_sort) {
    EXPECT_EQ(reb.index_of(b), 0u) << "the spatial sort should have put B first";
  }

  // The step right after the rebuild: forces and torques on both grains.
  ref.step();
  reb.step();
  EXPECT_TRUE(bitwise_equal(state_by_id(ref), state_by_id(reb))) << "first step after rebuild";
  EXPECT_TRUE(bitwise_equal(*ref.pair_history(a, b), *reb.pair_history(a, b)));

  bool a_crossed = false, b_crossed = false, b_first = false;
  for (int s = 0; s < kRun; ++s) {
    if (s % kEvery == 0)
      reb.rebuild();
    ref.step();
    reb.step();
    a_crossed |= reb.particles().x[reb.index_of(a)] > 3 * kCell;
    b_crossed |= reb.particles().x[reb.index_of(b)] > 3 * kCell;
    b_first |= reb.index_of(b) == 0;
    const auto sr = ref.pair_history(a, b), sb = reb.pair_history(a, b);
    ASSERT_TRUE(sr && sb) << "pair lost at step " << s;
    ASSERT_TRUE(bitwise_equal(*sr, *sb)) << "spring at step " << s;
    ASSERT_TRUE(bitwise_equal(ref.body_history(0, b), reb.body_history(0, b)))
        << "wall spring at step " << s;
    ASSERT_TRUE(bitwise_equal(state_by_id(ref), state_by_id(reb))) << "state at step " << s;
  }
  EXPECT_TRUE(a_crossed && b_crossed) << "A or B never crossed the cell boundary";
  if (c.layout == Layout::same_cell && c.spatial_sort) {
    EXPECT_TRUE(b_first) << "the re-sort never swapped A and B";
  }
  EXPECT_EQ(ref.rebuilds(), 1) << "the reference twin was meant never to rebuild";
  EXPECT_EQ(reb.rebuilds(), 1 + 1 + (kRun + kEvery - 1) / kEvery);
  // Still sticking at the end: the comparison covered the history, not a Coulomb-capped force.
  EXPECT_LT(test::norm(*reb.pair_history(a, b)), 0.9 * pair_limit(reb, a, b).spring_max);
  EXPECT_LT(test::norm(reb.body_history(0, b)), 0.9 * wall_limit(reb, b).spring_max);
  // The spring resists A's sliding: the force on A points along -x.
  EXPECT_LT(reb.particles().fx[reb.index_of(a)], 0.0);
}

std::vector<Case> all_cases() {
  std::vector<Case> out;
  for (Layout l : {Layout::stacked, Layout::same_cell, Layout::inverted})
    for (bool sort : {true, false})
      for (bool rev : {false, true})
        out.push_back({l, sort, rev});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Layouts, ShearedPair, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case> &info) {
                           return fmt::format("{}_{}_{}", layout_name(info.param.layout),
                                              info.param.spatial_sort ? "sorted" : "unsorted",
                                              info.param.reversed_ids ? "ids_7_3" : "ids_3_7");
                         });

// A dense random bed (400 grains, bottom wall, gravity), settled briefly, then run with a
// forced rebuild every few steps against a twin that only rebuilds when its skin requires.
// The bed is held in a fence of fixed grains in the middle of the periodic box.
// Bitwise identity is not promised here (ARCHITECTURE.md, "Determinism"): each grain sums its
// contacts in pair-list order, and a rebuild at another time may list them in another order
// (re-sort, a neighbour changing cell), which rounds differently at the last bit. What a
// rebuild must carry is the history, checked below to far better than any lost spring allows.
constexpr std::size_t kBedGrains = 400;

class DenseBed : public ::testing::TestWithParam<bool> {
protected:
  static Simulation make_bed(bool spatial_sort) {
    SimulationSetup s;
    s.box = test::make_box(0.02, 0.02, 0.03);
    s.walls = {PlaneWall{0.0, true}};
    s.spatial_sort = spatial_sort;
    s.groups = {Group{}, test::kinematic_group(Motion::prescribed, 0.0)};
    Box fence = test::make_box(0.017, 0.017, 0.018);
    fence.lo[0] = fence.lo[1] = 0.003;
    const double d = s.material.diameter;
    Box region = test::make_box(fence.hi[0] - d, fence.hi[1] - d, 0.03);
    region.lo[0] = fence.lo[0] + d;
    region.lo[1] = fence.lo[1] + d;
    Particles p = test::random_lattice(region, kBedGrains, 20240611u);
    test::add_fence(p, fence, 1001, 1);
    Simulation sim(s, std::move(p));
    // 80 ms: the jittered stack has collapsed into a dense bed (about 740 grain-grain
    // contacts) and is still moving (kinetic energy about 1e-7 J, a rebuild every ~100 steps).
    sim.run(8000);
    return sim;
  }
  static const Simulation &settled_bed(bool spatial_sort) {
    static const Simulation sorted = make_bed(true), unsorted = make_bed(false);
    return spatial_sort ? sorted : unsorted;
  }
};

// History, not round-off, is what a rebuild must carry: a lost or mis-signed spring changes the
// forces at once by O(1) of the tangential force. Over a short run the twins must agree far
// better than that even where the summation order changed: 1e-9 of the largest velocity
// (spin) on every velocity (spin) component after 300 steps and 75 forced rebuilds (measured:
// about 2e-13).
TEST_P(DenseBed, ForcedRebuildsKeepTrajectoriesWithinRoundOff) {
  Simulation ref = settled_bed(GetParam());
  Simulation reb = ref;
  constexpr int kSteps = 300, kEvery = 4;
  for (int s = 0; s < kSteps; ++s) {
    if (s % kEvery == 0)
      reb.rebuild();
    ref.step();
    reb.step();
  }
  const auto sr = state_by_id(ref), sb = state_by_id(reb);
  for (int f : {3, 4, 5, 6, 7, 8})
    EXPECT_LT(test::max_field_diff(sr, sb, f), 1e-9) << test::kStateNames[f];
}

INSTANTIATE_TEST_SUITE_P(SpatialSort, DenseBed, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool> &info) {
                           return info.param ? "sorted" : "unsorted";
                         });

} // namespace
} // namespace granlift
