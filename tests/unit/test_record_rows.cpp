// Rows of a record packed to bytes and back (core/record.hpp): what a grain, a spring with a
// body or a contact carries to another rank is every field of its table, bit for bit.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "granlift/core/particles.hpp"
#include "granlift/forces/contact_forces.hpp"
#include "granlift/io/archive.hpp"
#include "granlift/io/record_archive.hpp"

namespace granlift {
namespace {

Particles some_grains(std::size_t n) {
  Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    const double pos[3] = {0.1 * double(k), -0.2 * double(k), 1.0 / double(k + 3)};
    const double vel[3] = {std::nextafter(1.0, 2.0) * double(k), -0.0, 3e-300};
    const double omega[3] = {double(k), std::numeric_limits<double>::denorm_min(), -1.5};
    p.push_back(std::int64_t(1000 + 7 * k), pos, vel, omega, 1e-3 * (1 + 0.01 * double(k)),
                2500, std::uint8_t(k % 3));
    p.species.back() = std::uint8_t(k % 2);
    p.fx.back() = 1e-7 * double(k), p.tz.back() = -2e-9 * double(k);
  }
  return p;
}

// Row k of a equals row m of b in every field, bit for bit.
void expect_same_row(const Particles &a, std::size_t k, const Particles &b, std::size_t m) {
  for_each_field_pair(a, b, [&](const FieldInfo &info, const auto &va, const auto &vb) {
    EXPECT_EQ(std::memcmp(&va[k], &vb[m], sizeof(va[k])), 0) << info.name << " of row " << k;
  });
}

TEST(RecordRows, PackedGrainsComeBackWithEveryFieldBitForBit) {
  const Particles p = some_grains(8);
  const std::vector<std::uint32_t> rows = {5, 0, 7, 2};
  std::vector<std::byte> bytes = {std::byte{42}}; // packing appends
  pack_rows(p, rows, bytes);
  EXPECT_EQ(bytes.size(), 1 + rows.size() * row_bytes<Particles>());
  Particles q = some_grains(1); // unpacking appends
  EXPECT_EQ(unpack_rows(q, std::span(bytes).subspan(1)), rows.size());
  ASSERT_EQ(q.size(), 1 + rows.size());
  EXPECT_EQ(field_of_wrong_length(q, q.size()), nullptr);
  for (std::size_t m = 0; m < rows.size(); ++m)
    expect_same_row(p, rows[m], q, 1 + m);
  expect_same_row(some_grains(1), 0, q, 0);
}

TEST(RecordRows, ADerivedArrayOutsideTheTableDoesNotTravel) {
  // BodyHistory's nine components (tangential and rolling springs, force) go; known_zero
  // (derived, emptied at every reorder) is not in its table and does not.
  EXPECT_EQ(row_bytes<BodyHistory>(), 9 * sizeof(double));
}

TEST(RecordRows, BytesThatAreNotWholeRowsAreRefused) {
  const Particles p = some_grains(2);
  std::vector<std::byte> bytes;
  const std::vector<std::uint32_t> rows = {0, 1};
  pack_rows(p, rows, bytes);
  bytes.pop_back();
  Particles q;
  EXPECT_THROW(unpack_rows(q, bytes), std::invalid_argument);
  EXPECT_EQ(q.size(), 0u);
}

// A checkpoint of an earlier version lacks the fields added since (the rolling springs): they
// read as zeros of the record's length; a missing field of the first version is refused.
TEST(RecordArchive, AFieldAddedLaterReadsAsZerosFromAnEarlierArchive) {
  ContactState c;
  c.reset(5);
  c.hx[2] = 1.5, c.fz[4] = -2.0, c.ux[1] = 3.0;
  Archive now, earlier;
  put_fields(now, "p.", c);
  for_each_field(c, [&](const FieldInfo &f, const std::vector<double> &v) {
    if (!f.added_later) earlier.put(std::string("p.") + f.name, v);
  });
  ContactState back;
  EXPECT_EQ(get_fields(now, "p.", back, "pair"), 5u);
  EXPECT_EQ(back.ux[1], 3.0);
  EXPECT_EQ(get_fields(earlier, "p.", back, "pair"), 5u);
  EXPECT_EQ(back.hx[2], 1.5);
  EXPECT_EQ(back.fz[4], -2.0);
  EXPECT_EQ(back.ux, std::vector<double>(5, 0.0));
  EXPECT_EQ(back.mr_z, std::vector<double>(5, 0.0));
  Archive broken;
  for_each_field(c, [&](const FieldInfo &f, const std::vector<double> &v) {
    if (std::string(f.name) != "hy") broken.put(std::string("p.") + f.name, v);
  });
  EXPECT_THROW(get_fields(broken, "p.", back, "pair"), std::runtime_error);
}

} // namespace
} // namespace granlift
