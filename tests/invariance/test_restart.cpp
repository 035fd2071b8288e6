// Exact restart of the engine: a run saved at step k into a checkpoint archive (HDF5, with
// checksum), read back and continued gives bitwise the state, body forces and springs of the
// run that never stopped. The bed is the thread test's: three layers of the benchmark bed
// dragged by the bottom wall past a cylinder, with rebuilds and re-sorts before and after the
// save, so the pair list and its history must come back as they were.
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "granlift/io/archive.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/h5.hpp"
#include "granlift/io/state_archive.hpp"
#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

using test::bitwise_equal;

SimulationSetup setup(double rolling_friction = 0.0) {
  return test::dragged_slab_setup(rolling_friction);
}
Particles slab() { return test::dragged_slab(); }

struct Trace {
  std::vector<std::array<double, 3>> cylinder, wall;
};

void record(const Simulation &sim, Trace &t) {
  t.cylinder.push_back(sim.cylinder_force());
  t.wall.push_back(sim.wall_force(0));
}

std::filesystem::path temp_file(const char *name) {
  return std::filesystem::temp_directory_path() /
         (std::string("granlift_test_") + std::to_string(::getpid()) + "_" + name);
}

constexpr int kBefore = 120, kAfter = 180;

// The paper's model (0) and a rolling resistance of mu_r = 0.1 (its springs in the checkpoint).
class RestartOfModel : public ::testing::TestWithParam<double> {};

TEST_P(RestartOfModel, ContinuedFromACheckpointIsBitwiseTheUninterruptedRun) {
  const double mu_r = GetParam();
  const Particles grains = slab();
  Trace straight, resumed;
  Simulation ref(setup(mu_r), grains);
  for (int s = 0; s < kBefore + kAfter; ++s) {
    ref.step();
    record(ref, straight);
  }

  Simulation first(setup(mu_r), grains);
  for (int s = 0; s < kBefore; ++s) {
    first.step();
    record(first, resumed);
  }
  const std::int64_t rebuilds_before = first.rebuilds();
  const auto file = temp_file("restart.h5");
  {
    Archive a;
    put_state(a, "sim.", first.state());
    a.write(file, "granlift-test", 1);
  }
  const Archive back = Archive::read(file, "granlift-test", 1);
  std::filesystem::remove(file);
  Simulation second(setup(mu_r), get_state(back, "sim."));
  EXPECT_EQ(second.step_count(), kBefore);
  for (int s = 0; s < kAfter; ++s) {
    second.step();
    record(second, resumed);
  }
  ASSERT_GT(rebuilds_before, 1);
  ASSERT_GT(second.rebuilds(), rebuilds_before) << "no rebuild after the restart";
  EXPECT_EQ(second.particles().id, ref.particles().id) << "array order";
  EXPECT_TRUE(bitwise_equal(test::state_by_id(second), test::state_by_id(ref)));
  for (int s = 0; s < kBefore + kAfter; ++s) {
    ASSERT_TRUE(bitwise_equal(resumed.cylinder[s], straight.cylinder[s])) << "step " << s;
    ASSERT_TRUE(bitwise_equal(resumed.wall[s], straight.wall[s])) << "step " << s;
  }
  for (const std::int64_t id : ref.particles().id) {
    ASSERT_TRUE(bitwise_equal(second.body_history(0, id), ref.body_history(0, id))) << id;
    ASSERT_TRUE(bitwise_equal(second.body_history(1, id), ref.body_history(1, id))) << id;
    ASSERT_TRUE(bitwise_equal(second.body_rolling_history(0, id), ref.body_rolling_history(0, id)))
        << id;
    ASSERT_TRUE(bitwise_equal(second.body_rolling_history(1, id), ref.body_rolling_history(1, id)))
        << id;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, RestartOfModel, ::testing::Values(0.0, 0.1),
                         [](const ::testing::TestParamInfo<double> &info) {
                           return info.param == 0.0 ? std::string("PaperModel")
                                                    : std::string("RollingResistance");
                         });

TEST(Restart, ADamagedOrForeignCheckpointIsRefused) {
  Simulation sim(setup(), slab());
  sim.run(10);
  const auto file = temp_file("damaged.h5");
  Archive a;
  put_state(a, "sim.", sim.state());
  a.write(file, "granlift-test", 1);
  EXPECT_THROW(Archive::read(file, "granlift-test", 2), std::runtime_error) << "version";
  EXPECT_THROW(Archive::read(file, "other-format", 1), std::runtime_error) << "format";
  // Flip one byte in the middle of the file: a dataset's content or HDF5's metadata.
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    const auto size = std::streamoff(f.tellg());
    for (std::streamoff at : {size / 2, size - 8}) {
      f.seekg(at);
      char c;
      f.read(&c, 1);
      c = char(c ^ 0x5a);
      f.seekp(at);
      f.write(&c, 1);
    }
  }
  EXPECT_THROW(Archive::read(file, "granlift-test", 1), std::runtime_error);
  std::filesystem::remove(file);
  EXPECT_THROW(Archive::read(file, "granlift-test", 1), std::runtime_error) << "missing file";
}

TEST(Restart, ACheckpointWriteThatFailsHalfwayLeavesThePreviousOneIntact) {
  Simulation sim(setup(), slab());
  const auto file = temp_file("atomic.h5");
  Archive a;
  put_state(a, "sim.", sim.state());
  a.write(file, "granlift-test", 1);
  const std::uint64_t before = Archive::read(file, "granlift-test", 1).checksum();
  // A write that dies after its first datasets (a full disk, a crash inside HDF5).
  EXPECT_THROW(h5::write_atomic(file,
                                [&](const h5::File &f) {
                                  h5::write<double>(f, "x", sim.particles().x);
                                  throw std::runtime_error("disk full");
                                }),
               std::runtime_error);
  EXPECT_EQ(Archive::read(file, "granlift-test", 1).checksum(), before);
  for (const auto &e : std::filesystem::directory_iterator(file.parent_path()))
    EXPECT_NE(temporary_target(e.path().filename()), file.filename().string())
        << "temporary file left: " << e.path();
  std::filesystem::remove(file);
}

TEST(Restart, AStateThatDoesNotFitTogetherIsRefused) {
  Simulation sim(setup(), slab());
  SimulationState s = sim.state();
  s.pairs.topo.j.back() = std::uint32_t(s.particles.size()); // index out of range
  EXPECT_THROW(Simulation(setup(), s), std::invalid_argument);
  s = sim.state();
  s.ref_x.pop_back();
  EXPECT_THROW(Simulation(setup(), s), std::invalid_argument);
}

} // namespace
} // namespace granlift
