// Particle snapshots (io/snapshot.hpp): the HDF5 file holds every grain sorted by id with its
// state, and snapshots.xdmf indexes the snapshots up to the current step in step order.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "granlift/io/h5.hpp"
#include "granlift/io/snapshot.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count(const std::string &text, const std::string &what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++n;
  return n;
}

TEST(Snapshot, HoldsEveryGrainByIdAndIsIndexedInStepOrder) {
  const fs::path dir = fs::temp_directory_path() / ("granlift_snap_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  Particles p;
  const double zero[3] = {0, 0, 0};
  for (std::int64_t id : {5, 2, 9}) {
    const double x[3] = {1e-3 * double(id), 2e-3, 3e-3}, v[3] = {double(id), 0, -1};
    p.push_back(id, x, v, zero, 1.5e-3, 2500.0, std::uint8_t(id % 3));
  }
  write_particle_snapshot(dir, p, 500, 0.5);
  write_particle_snapshot(dir, p, 1000, 1.0); // a later step
  write_particle_snapshot(dir, p, 0, 0.0);    // rerun from the start: later ones not indexed

  const h5::File f = h5::File::open_read(dir / "snapshots" / "particles_0000000500.h5");
  EXPECT_EQ(h5::read<std::int64_t>(f, "id"), (std::vector<std::int64_t>{2, 5, 9}));
  const auto pos = h5::read<double>(f, "position");
  ASSERT_EQ(pos.size(), 9u);
  EXPECT_DOUBLE_EQ(pos[0], 2e-3) << "x of id 2";
  EXPECT_DOUBLE_EQ(pos[3], 5e-3) << "x of id 5";
  const auto vel = h5::read<double>(f, "velocity");
  EXPECT_DOUBLE_EQ(vel[6], 9.0) << "vx of id 9";
  EXPECT_EQ(h5::read<std::uint8_t>(f, "group"), (std::vector<std::uint8_t>{2, 2, 0}));
  EXPECT_EQ(h5::read<double>(f, "diameter"), (std::vector<double>(3, 1.5e-3)));
  EXPECT_EQ(h5::read_u64_attribute(f, "step"), 500u);
  EXPECT_DOUBLE_EQ(h5::read_double_attribute(f, "time_s"), 0.5);

  const std::string index0 = read(dir / "snapshots.xdmf");
  EXPECT_EQ(count(index0, "<Grid Name=\"step"), 1u) << index0;
  write_particle_snapshot(dir, p, 500, 0.5);
  const std::string index = read(dir / "snapshots.xdmf");
  EXPECT_EQ(count(index, "<Grid Name=\"step"), 2u) << index;
  EXPECT_LT(index.find("particles_0000000000.h5"), index.find("particles_0000000500.h5"));
  EXPECT_EQ(index.find("particles_0000001000.h5"), std::string::npos);
  EXPECT_NE(index.find("NumberOfElements=\"3\""), std::string::npos);
  for (const auto &e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  fs::remove_all(dir);
}

} // namespace
} // namespace granlift
