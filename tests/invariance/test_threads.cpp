// Thread-count invariance (STYLE habit 5): per-contact forces, reduced per particle in a fixed
// order, and body totals summed over fixed blocks in block order, give the same bits for 1, 2,
// 3, 8 and 16 threads. A few layers of the benchmark bed, dragged by the bottom wall into a
// cylinder; with the paper's model and with a rolling resistance (its springs too).
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

using test::bitwise_equal;

// The bed: test::dragged_slab (invariance_util.hpp).
struct Record {
  std::vector<test::GrainState> state;
  std::vector<std::int64_t> order;                   // id by array index
  std::vector<std::array<double, 3>> cylinder, wall; // force of each step
  std::vector<std::int64_t> cylinder_contacts, wall_contacts;
  std::vector<std::array<double, 3>> wall_spring, cylinder_spring; // by id, at the end
  std::vector<std::array<double, 3>> wall_rolling, cylinder_rolling;
  double kinetic = 0, rotational = 0;
  std::int64_t rebuilds = 0;
};

constexpr int kSteps = 300;

Particles slab() { return test::dragged_slab(); }

Record run_with(int threads, const Particles &grains, double rolling_friction) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  EXPECT_EQ(omp_get_max_threads(), threads);
  Record r;
  {
    Simulation sim(test::dragged_slab_setup(rolling_friction), grains);
    for (int s = 0; s < kSteps; ++s) {
      sim.step();
      r.cylinder.push_back(sim.cylinder_force());
      r.wall.push_back(sim.wall_force(0));
      r.cylinder_contacts.push_back(sim.cylinder_contacts());
      r.wall_contacts.push_back(sim.wall_contacts(0));
    }
    r.state = test::state_by_id(sim);
    r.order = sim.particles().id;
    for (const test::GrainState &g : r.state) {
      r.wall_spring.push_back(sim.body_history(0, g.id));
      r.cylinder_spring.push_back(sim.body_history(1, g.id));
      r.wall_rolling.push_back(sim.body_rolling_history(0, g.id));
      r.cylinder_rolling.push_back(sim.body_rolling_history(1, g.id));
    }
    r.kinetic = sim.kinetic_energy();
    r.rotational = sim.rotational_energy();
    r.rebuilds = sim.rebuilds();
  }
  omp_set_num_threads(before);
  return r;
}

// The paper's model (0) and a rolling resistance of mu_r = 0.1.
class ThreadCount : public ::testing::TestWithParam<double> {};

TEST_P(ThreadCount, BedDraggedPastCylinderIsBitwiseIdenticalFor1To16Threads) {
  const double mu_r = GetParam();
  const Particles grains = slab();
  ASSERT_GT(grains.size(), 1000u);
  ASSERT_LT(grains.size(), 2000u);
  const Record one = run_with(1, grains, mu_r);

  // The run exercises what it should: the cylinder and the bottom are touched, the list is
  // rebuilt (and re-sorted) several times.
  std::int64_t cyl_touch = 0;
  for (std::int64_t c : one.cylinder_contacts)
    cyl_touch += c;
  ASSERT_GT(cyl_touch, 0) << "no grain touched the cylinder";
  ASSERT_GT(one.wall_contacts.back(), 100);
  ASSERT_GT(one.rebuilds, 3);
  const auto loaded = [](const std::vector<std::array<double, 3>> &springs) {
    return std::count_if(springs.begin(), springs.end(),
                         [](const std::array<double, 3> &u) { return test::norm(u) > 0.0; });
  };
  if (mu_r > 0.0)
    ASSERT_GT(loaded(one.wall_rolling), 100) << "the rolling springs on the bottom are loaded";
  else
    ASSERT_EQ(loaded(one.wall_rolling), 0);
  ASSERT_GT(test::norm(one.cylinder.back()), 0.0);

  // 8 and 16: more threads than this machine's cores and than the list's segments.
  for (int threads : {2, 3, 8, 16}) {
    SCOPED_TRACE(fmt::format("{} threads against 1", threads));
    const Record r = run_with(threads, grains, mu_r);
    EXPECT_EQ(r.rebuilds, one.rebuilds);
    EXPECT_EQ(r.order, one.order) << "array order after the re-sorts";
    EXPECT_TRUE(bitwise_equal(r.state, one.state)) << "positions, velocities, spins, forces";
    for (int s = 0; s < kSteps; ++s) {
      ASSERT_TRUE(bitwise_equal(r.cylinder[s], one.cylinder[s])) << "cylinder force, step " << s;
      ASSERT_TRUE(bitwise_equal(r.wall[s], one.wall[s])) << "wall force, step " << s;
      ASSERT_EQ(r.cylinder_contacts[s], one.cylinder_contacts[s]) << "step " << s;
      ASSERT_EQ(r.wall_contacts[s], one.wall_contacts[s]) << "step " << s;
    }
    for (std::size_t k = 0; k < one.state.size(); ++k) {
      ASSERT_TRUE(bitwise_equal(r.wall_spring[k], one.wall_spring[k]))
          << "wall spring of id " << one.state[k].id;
      ASSERT_TRUE(bitwise_equal(r.cylinder_spring[k], one.cylinder_spring[k]))
          << "cylinder spring of id " << one.state[k].id;
      ASSERT_TRUE(bitwise_equal(r.wall_rolling[k], one.wall_rolling[k]))
          << "wall rolling spring of id " << one.state[k].id;
      ASSERT_TRUE(bitwise_equal(r.cylinder_rolling[k], one.cylinder_rolling[k]))
          << "cylinder rolling spring of id " << one.state[k].id;
    }
    EXPECT_TRUE(test::same_bits(r.kinetic, one.kinetic));
    EXPECT_TRUE(test::same_bits(r.rotational, one.rotational));
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ThreadCount, ::testing::Values(0.0, 0.1),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return info.param == 0.0 ? std::string("PaperModel")
                                                    : std::string("RollingResistance");
                         });

} // namespace
} // namespace granlift
