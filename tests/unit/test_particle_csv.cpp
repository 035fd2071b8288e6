// Particle state CSV: reading (any column order, every error class with file:line), the box
// check, and writing (sorted, full precision, atomic: tests/unit/test_atomic_file.cpp).
#include "granlift/io/particle_csv.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <unistd.h>

#include "granlift/core/material.hpp"
#include "granlift/io/errors.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

// Substring check with both strings in the failure message (gtest alone, no gmock).
::testing::AssertionResult contains(const std::string &text, const std::string &part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

const std::string header = "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n";

// A fresh folder per test (tests/temp_dir.hpp), prefixed with this file's name.
class TempDir : public granlift_test::TempDir {
public:
  TempDir() : granlift_test::TempDir("csv") {}
};

void write_text(const fs::path &file, const std::string &text) {
  std::ofstream(file, std::ios::binary) << text;
}

std::string read_text(const fs::path &file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ParticleCsv : public ::testing::Test {
protected:
  fs::path file(const std::string &text) {
    const fs::path f = dir.path() / "state.csv";
    write_text(f, text);
    return f;
  }
  // The message of the InputError that reading `text` raises; empty if it reads fine.
  std::string error_of(const std::string &text) {
    const fs::path f = file(text);
    try {
      read_particle_csv(f);
    } catch (const InputError &e) {
      return e.what();
    }
    return {};
  }
  std::string where(int line) const {
    return fmt::format("{}:{}:", (dir.path() / "state.csv").string(), line);
  }

  TempDir dir;
};

void expect_same(const Particles &a, const Particles &b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.vx, b.vx);
  EXPECT_EQ(a.vy, b.vy);
  EXPECT_EQ(a.vz, b.vz);
  EXPECT_EQ(a.wx, b.wx);
  EXPECT_EQ(a.wy, b.wy);
  EXPECT_EQ(a.wz, b.wz);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.density, b.density);
  EXPECT_EQ(a.inv_mass, b.inv_mass);
  EXPECT_EQ(a.inv_inertia, b.inv_inertia);
  EXPECT_EQ(a.group, b.group);
}

TEST_F(ParticleCsv, ReadsEveryColumnAndDerivesTheMass) {
  const Particles p = read_particle_csv(
      file(header + "7,0.1,0.2,0.3,1,2,3,4,5,6,0.0015,2500\n2,1e-3,2e-3,3e-3,0,0,-1,0,0,0,2e-3,"
                    "2600\n"));
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.id, (std::vector<std::int64_t>{7, 2}));
  EXPECT_EQ(p.x[0], 0.1);
  EXPECT_EQ(p.y[0], 0.2);
  EXPECT_EQ(p.z[0], 0.3);
  EXPECT_EQ(p.vx[0], 1.0);
  EXPECT_EQ(p.vy[0], 2.0);
  EXPECT_EQ(p.vz[0], 3.0);
  EXPECT_EQ(p.wx[0], 4.0);
  EXPECT_EQ(p.wy[0], 5.0);
  EXPECT_EQ(p.wz[0], 6.0);
  EXPECT_EQ(p.radius[0], 0.00075);
  EXPECT_EQ(p.density[1], 2600.0);
  EXPECT_EQ(p.vz[1], -1.0);
  EXPECT_DOUBLE_EQ(p.inv_mass[0], 1.0 / sphere_mass(0.0015, 2500));
  EXPECT_EQ(p.group, (std::vector<std::uint8_t>{0, 0}));
}

TEST_F(ParticleCsv, ColumnOrderDoesNotMatter) {
  const Particles in_order =
      read_particle_csv(file(header + "1,0.1,0.2,0.3,1,2,3,4,5,6,0.0015,2500\n"
                                      "2,0.4,0.5,0.6,7,8,9,10,11,12,0.002,2600\n"));
  const Particles shuffled = read_particle_csv(file("density,wz,x,diameter,vy,id,z,wx,vz,y,vx,wy\n"
                                                    "2500,6,0.1,0.0015,2,1,0.3,4,3,0.2,1,5\n"
                                                    "2600,12,0.4,0.002,8,2,0.6,10,9,0.5,7,11\n"));
  expect_same(in_order, shuffled);
}

TEST_F(ParticleCsv, SkipsBlankLinesCarriageReturnsAndSpaces) {
  const Particles p =
      read_particle_csv(file("\r\nid, x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\r\n\r\n"
                             "1, 0.1 ,0.2,0.3,0,0,0,0,0,0,0.0015,2500\r\n   \n"
                             "2,0.4,0.5,0.6,0,0,0,0,0,0,0.0015,+2500"));
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.x[0], 0.1);
  EXPECT_EQ(p.x[1], 0.4);
  EXPECT_EQ(p.density[1], 2500.0);
}

TEST_F(ParticleCsv, HeaderOnlyGivesAnEmptyStore) {
  EXPECT_EQ(read_particle_csv(file(header)).size(), 0u);
}

TEST_F(ParticleCsv, MissingColumnIsNamed) {
  EXPECT_EQ(error_of("id,x,y,z,vx,vy,vz,wx,wy,diameter,density\n"),
            where(1) + " missing column 'wz'");
  EXPECT_EQ(error_of("id,x,y,z,vx,vy,vz,diameter,density\n"),
            where(1) + " missing columns 'wx', 'wy', 'wz'");
}

TEST_F(ParticleCsv, UnknownAndRepeatedColumnsAreErrors) {
  EXPECT_EQ(error_of("id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,densty\n"),
            where(1) + " unknown column 'densty' (did you mean 'density'?)");
  EXPECT_TRUE(contains(error_of("id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density,colour\n"),
                       where(1) + " unknown column 'colour'"));
  EXPECT_EQ(error_of("id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density,x\n"),
            where(1) + " column 'x' appears twice");
}

TEST_F(ParticleCsv, WrongFieldCountNamesTheLine) {
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,0,0,0.001,2500\n\n2,0,0,0,0,0,0,0,0,0,0.001\n"),
            where(4) + " expected 12 fields, got 11");
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,0,0,0.001,2500,9\n"),
            where(2) + " expected 12 fields, got 13");
}

TEST_F(ParticleCsv, UnparsableNumbersNameTheColumn) {
  EXPECT_EQ(error_of(header + "1,0,0,0,0,abc,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'vy': expected a number, got 'abc'");
  EXPECT_EQ(error_of(header + "1,0,0,1.5x,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'z': expected a number, got '1.5x'");
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,,0,0.001,2500\n"),
            where(2) + " column 'wy': empty field");
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,0,0,1e999,2500\n"),
            where(2) + " column 'diameter': number '1e999' out of range");
}

TEST_F(ParticleCsv, IdsMustBeIntegers) {
  EXPECT_EQ(error_of(header + "1.5,0,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'id': expected an integer, got '1.5'");
  EXPECT_EQ(error_of(header + "99999999999999999999,0,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'id': integer '99999999999999999999' out of range");
}

TEST_F(ParticleCsv, NonFiniteValuesAreErrors) {
  EXPECT_EQ(error_of(header + "1,nan,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'x': non-finite value 'nan'");
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,-inf,0,0,0,0.001,2500\n"),
            where(2) + " column 'vz': non-finite value '-inf'");
}

TEST_F(ParticleCsv, DiameterAndDensityMustBePositive) {
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,0,0,0,2500\n"),
            where(2) + " column 'diameter' must be > 0, got 0");
  EXPECT_EQ(error_of(header + "1,0,0,0,0,0,0,0,0,0,0.001,-1\n"),
            where(2) + " column 'density' must be > 0, got -1");
}

TEST_F(ParticleCsv, DuplicateIdNamesBothLines) {
  EXPECT_EQ(error_of(header + "7,0,0,0,0,0,0,0,0,0,0.001,2500\n"
                              "8,0,0,0,0,0,0,0,0,0,0.001,2500\n"
                              "7,0,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(4) + " duplicate id 7 (first on line 2)");
}

TEST_F(ParticleCsv, IdsOutsideTheEnginesRangeNameTheLine) {
  EXPECT_EQ(error_of(header + "-1,0,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'id': -1 lies outside [0, 2^32)");
  EXPECT_EQ(error_of(header + "4294967296,0,0,0,0,0,0,0,0,0,0.001,2500\n"),
            where(2) + " column 'id': 4294967296 lies outside [0, 2^32)");
  EXPECT_EQ(read_particle_csv(file(header + "4294967295,0,0,0,0,0,0,0,0,0,0.001,2500\n")).id[0],
            4294967295);
}

// 1/m and 1/I feed the integrator: a diameter whose cube under- or overflows is refused.
TEST_F(ParticleCsv, GrainsWhoseMassIsNotARepresentableNumberAreRefused) {
  EXPECT_TRUE(contains(error_of(header + "1,0,0,0,0,0,0,0,0,0,1e-120,2500\n"),
                       where(2) + " diameter 1e-120 and density 2500 give a grain mass of"));
  EXPECT_TRUE(contains(error_of(header + "1,0,0,0,0,0,0,0,0,0,1e120,2500\n"),
                       where(2) + " diameter 1e120"));
  EXPECT_TRUE(contains(error_of(header + "1,0,0,0,0,0,0,0,0,0,0.001,1e-320\n"), where(2)));
}

TEST_F(ParticleCsv, TextAndFileGiveTheSameStoreAndTheSameMessages) {
  const std::string text = header + "3,0.1,0.2,0.3,1,2,3,4,5,6,0.0015,2500\n"
                                    "1,0.4,0.5,0.6,0,0,0,0,0,0,0.002,2600\n";
  expect_same(parse_particle_csv(text, "mem"), read_particle_csv(file(text)));
  try {
    parse_particle_csv(header + "1,0,0,0,0,0,0,0,0,0,0.001\n", "mem.csv");
    FAIL() << "no error for a short row";
  } catch (const InputError &e) {
    EXPECT_EQ(std::string(e.what()), "mem.csv:2: expected 12 fields, got 11");
  }
  EXPECT_THROW(parse_particle_csv("", "x"), InputError);
}

TEST_F(ParticleCsv, EmptyAndMissingFilesAreErrors) {
  EXPECT_TRUE(contains(error_of("\n\n"), "empty file"));
  const fs::path absent = dir.path() / "absent.csv";
  try {
    read_particle_csv(absent);
    FAIL() << "no error for a missing file";
  } catch (const InputError &e) {
    EXPECT_EQ(std::string(e.what()), fmt::format("particle file '{}' not found", absent.string()));
  }
}

Particles two_particles() {
  Particles p;
  const double pos[3] = {0.01, 0.02, 0.03};
  const double vel[3] = {0, 0, 0};
  const double omega[3] = {0, 0, 0};
  const double above[3] = {0.01, 0.02, 0.06};
  p.push_back(42, pos, vel, omega, 0.0015, 2500);
  p.push_back(43, above, vel, omega, 0.0015, 2500);
  return p;
}

TEST(CheckParticlesInBox, AcceptsCentresInsideAlongZAnyWhereAlongXY) {
  Particles p = two_particles();
  Box box;
  box.hi[0] = box.hi[1] = 0.005;  // x, y are periodic: the caller wraps them
  EXPECT_NO_THROW(check_particles_in_box(p, box));
  p.z[0] = box.hi[2];
  EXPECT_NO_THROW(check_particles_in_box(p, box));
}

TEST(CheckParticlesInBox, RefusesCentresOutsideAlongZNamingTheId) {
  Particles p = two_particles();
  Box box;
  p.z[1] = -0.001;
  try {
    check_particles_in_box(p, box);
    FAIL() << "no error for a grain below the box";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), "particle id 43: z = -0.001"));
  }
  p.z[1] = 1.5;
  EXPECT_THROW(check_particles_in_box(p, box), InputError);
}

TEST(CheckParticlesInBox, RefusesNonFiniteCoordinatesNamingTheId) {
  Particles p = two_particles();
  p.y[0] = std::nan("");
  try {
    check_particles_in_box(p, Box{});
    FAIL() << "no error for a NaN coordinate";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), "particle id 42: non-finite position"));
  }
}

// Two grains of diameter d along x with their centres `gap` apart, in a 1 cm box.
Particles pair_at(double gap, double d = 0.0015, double x0 = 0.004) {
  Particles p;
  const double zero[3] = {0, 0, 0};
  const double a[3] = {x0, 0.005, 0.005}, b[3] = {x0 + gap, 0.005, 0.005};
  p.push_back(7, a, zero, zero, d, 2500);
  p.push_back(9, b, zero, zero, d, 2500);
  return p;
}

std::string overlap_error(const Particles &p, const Box &box) {
  try {
    check_particles_in_box(p, box);
  } catch (const InputError &e) {
    return e.what();
  }
  return {};
}

TEST(CheckParticleOverlaps, OverlapsAboveHalfTheSmallerDiameterAreRefusedNamingBothIds) {
  const Box box = make_box(0.01, 0.01, 0.01);
  const double d = 0.0015;
  // The densest contacts of a healthy packing (about 0.1 d in front of a dragged cylinder).
  EXPECT_EQ(overlap_error(pair_at(d - 0.15 * d), box), "");
  EXPECT_EQ(overlap_error(pair_at(d - 0.45 * d), box), "");
  const std::string message = overlap_error(pair_at(d - 0.6 * d), box);
  EXPECT_TRUE(contains(message, "particles id 7 and id 9 overlap by 0.6 of the smaller diameter"));
  EXPECT_TRUE(contains(message, "at most 0.5 is accepted"));
  EXPECT_EQ(kMaxInputOverlap, kOverlapLimit);
  // A grain listed twice at the same place.
  EXPECT_TRUE(contains(overlap_error(pair_at(0.0), box), "overlap by 1 of the smaller diameter"));
  // The fraction is of the smaller grain: a small grain more than half inside a large one
  // (centres 1.88 mm apart, radii 2 and 0.6 mm: overlap 0.72 mm, 0.6 of 1.2 mm).
  Particles mixed;
  const double zero[3] = {0, 0, 0};
  const double a[3] = {0.005, 0.005, 0.005}, b[3] = {0.005 + 0.00188, 0.005, 0.005};
  mixed.push_back(1, a, zero, zero, 0.004, 2500);
  mixed.push_back(2, b, zero, zero, 0.0012, 2500);
  EXPECT_TRUE(contains(overlap_error(mixed, box), "overlap by 0.6 of the smaller diameter"));
}

TEST(CheckParticleOverlaps, PeriodicImagesAlongXAndYCountButNotAlongZ) {
  const Box box = make_box(0.01, 0.01, 0.01);
  const double d = 0.0015;
  // Centres 0.0003 and 0.0097: 0.0006 apart through the periodic boundary in x.
  Particles p = pair_at(0.0094, d, 0.0003);
  EXPECT_TRUE(contains(overlap_error(p, box), "particles id 7 and id 9 overlap by 0.6"));
  // Outside the box along x (the caller wraps later): the same pair.
  p.x[1] -= 0.03;
  EXPECT_TRUE(contains(overlap_error(p, box), "particles id 7 and id 9"));
  // Along z the box is bounded: grains at the bottom and the top do not touch.
  Particles q;
  const double zero[3] = {0, 0, 0};
  const double lo[3] = {0.005, 0.005, 0.0005}, hi[3] = {0.005, 0.005, 0.0095};
  q.push_back(1, lo, zero, zero, d, 2500);
  q.push_back(2, hi, zero, zero, d, 2500);
  EXPECT_EQ(overlap_error(q, box), "");
}

TEST(CheckParticleOverlaps, FindsTheOneOverlapAmongManyGrainsAndCopesWithExtremeSizes) {
  // A square lattice of 20 x 20 x 5 grains, spacing 1.01 d; then one grain moved onto another.
  const double d = 0.0015, s = 1.01 * d;
  const Box box = make_box(20 * s, 20 * s, 10 * s);
  Particles p;
  const double zero[3] = {0, 0, 0};
  std::int64_t id = 0;
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) {
        const double pos[3] = {(i + 0.5) * s, (j + 0.5) * s, (k + 0.5) * s};
        p.push_back(id++, pos, zero, zero, d, 2500);
      }
  EXPECT_EQ(overlap_error(p, box), "");
  p.x[1234] += 0.6 * d;  // 0.59 d into its neighbour
  EXPECT_TRUE(contains(overlap_error(p, box), "particles id 1234 and id 1235 overlap"));
  // Grains far smaller than the box, or larger than it: no grid blow-up, no false alarm.
  Particles tiny = pair_at(1e-9, 1e-12);
  EXPECT_EQ(overlap_error(tiny, make_box(1.0, 1.0, 1.0)), "");
  Particles huge = pair_at(0.001, 1.0);
  EXPECT_TRUE(contains(overlap_error(huge, make_box(0.01, 0.01, 0.01)), "overlap"));
}

Particles random_particles(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::int64_t> ids(n);
  std::iota(ids.begin(), ids.end(), std::int64_t{0});
  std::shuffle(ids.begin(), ids.end(), rng);
  Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    const double pos[3] = {u(rng), u(rng), u(rng)};
    const double vel[3] = {u(rng), u(rng) * 1e-300, u(rng) * 1e300};
    const double omega[3] = {u(rng), 1.0 / 3.0, -0.0};
    p.push_back(ids[i], pos, vel, omega, 1e-3 * (1.5 + u(rng)), 2500 * (1.1 + u(rng)));
  }
  return p;
}

// The store as write_particle_csv lays it out: rows in id order.
Particles sorted_by_id(const Particles &p) {
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  Particles s = p;
  s.permute(order);
  return s;
}

TEST_F(ParticleCsv, WriteThenReadRoundTripsEveryBit) {
  const Particles p = random_particles(500, 1);
  const fs::path f = dir.path() / "out.csv";
  write_particle_csv(f, p);
  const Particles back = read_particle_csv(f);
  expect_same(back, sorted_by_id(p));
  EXPECT_TRUE(std::signbit(back.wz[0]));
}

TEST_F(ParticleCsv, WriteSortsRowsByIdWithFullPrecision) {
  Particles p;
  const double pos[3] = {0.1, 0.2, 0.3};
  const double zero[3] = {0, 0, 0};
  p.push_back(5, pos, zero, zero, 0.0015, 2500);
  p.push_back(-1, zero, zero, zero, 0.002, 2600);
  p.push_back(3, zero, zero, zero, 0.0015, 2500);
  const fs::path f = dir.path() / "out.csv";
  write_particle_csv(f, p);
  EXPECT_EQ(read_text(f), header + "-1,0,0,0,0,0,0,0,0,0,0.002,2600\n"
                                   "3,0,0,0,0,0,0,0,0,0,0.0015,2500\n"
                                   "5,0.10000000000000001,0.20000000000000001,0.29999999999999999,"
                                   "0,0,0,0,0,0,0.0015,2500\n");
}

TEST_F(ParticleCsv, AtomicWritesLeaveNoTemporaryFileBehind) {
  const fs::path f = dir.path() / "out.csv";
  write_particle_csv(f, random_particles(10, 2));
  write_particle_csv(f, random_particles(20, 3));
  EXPECT_EQ(read_particle_csv(f).size(), 20u);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"out.csv"}));
}

TEST_F(ParticleCsv, LargeFileRoundTrips) {
  const Particles p = random_particles(20000, 4);
  const fs::path f = dir.path() / "big.csv";
  write_particle_csv(f, p);
  expect_same(read_particle_csv(f), sorted_by_id(p));
}

} // namespace
} // namespace granlift
