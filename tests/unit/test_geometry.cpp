// Distances and normals to the rigid bodies (geometry/distance.hpp): the gap to a bottom and to a
// top wall, positive on the grains' side; the cylinder's offset, distance and outward normal,
// through the periodic boundary along x to the nearest image of the axis.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "granlift/geometry/distance.hpp"

namespace granlift {
namespace {

TEST(GeometryWall, GapIsPositiveOnTheGrainsSideOfABottomAndOfATop) {
  const PlaneWall bottom{0.01, true, 0.0, 0.0}, top{0.05, false, 0.0, 0.0};
  EXPECT_EQ(wall_normal_z(bottom), 1.0);
  EXPECT_EQ(wall_normal_z(top), -1.0);
  // A centre 2 mm above the bottom and 2 mm below the top.
  EXPECT_NEAR(wall_gap(bottom, 0.012), 0.002, 1e-15);
  EXPECT_NEAR(wall_gap(top, 0.048), 0.002, 1e-15);
  // Beyond the plane (sunk into the wall) the gap is negative.
  EXPECT_LT(wall_gap(bottom, 0.009), 0.0);
  EXPECT_LT(wall_gap(top, 0.051), 0.0);
  // The offset is along +z whatever the side: the lever arm from the plane to the centre.
  EXPECT_NEAR(wall_offset(top, 0.048), -0.002, 1e-15);
  EXPECT_NEAR(wall_offset(bottom, 0.012), 0.002, 1e-15);
}

TEST(GeometryWall, TopGapIsTheHeightMinusZToTheBit) {
  // -(z - h) and h - z are the same double; a grain's overlap r - gap does not depend on it.
  const PlaneWall top{0.037, false, 0.0, 0.0};
  for (const double z : {0.0, 0.011, 0.03699999, 0.037, 0.0371, 1e-300})
    EXPECT_EQ(1.5e-3 - wall_gap(top, z), 1.5e-3 - (top.height - z)) << z;
}

struct PeriodicCylinder : ::testing::Test {
  Box box = make_box(0.10, 0.02, 0.08);
  Cylinder cyl{0.095, 0.04, 0.01}; // axis 5 mm from the upper x boundary
};

TEST_F(PeriodicCylinder, OffsetIsToTheNearestImageAcrossTheBoundary) {
  // x = 0.003 is 8 mm beyond the axis through the boundary, not 92 mm before it.
  const AxisOffset o = cylinder_offset(box, cyl, 0.003, 0.046);
  EXPECT_NEAR(o.dx, 0.008, 1e-15);
  EXPECT_NEAR(o.dz, 0.006, 1e-15);
  EXPECT_NEAR(o.dist(), 0.010, 1e-15);
  EXPECT_NEAR(o.dist2(), 1e-4, 1e-18);
  EXPECT_NEAR(o.dist_hypot(), 0.010, 1e-15);
  EXPECT_NEAR(cylinder_dx(box, cyl, 0.003), 0.008, 1e-15);
  // The same point one period further along x gives the same offset.
  EXPECT_NEAR(cylinder_offset(box, cyl, 0.103, 0.046).dx, 0.008, 1e-15);
  // Before the axis, inside the box: negative dx.
  EXPECT_NEAR(cylinder_offset(box, cyl, 0.090, 0.04).dx, -0.005, 1e-15);
}

TEST_F(PeriodicCylinder, NormalPointsFromTheAxisToTheGrainWithUnitLength) {
  const AxisOffset o = cylinder_offset(box, cyl, 0.003, 0.046);
  const double rho = o.dist();
  EXPECT_NEAR(o.nx(rho), 0.8, 1e-14);
  EXPECT_NEAR(o.nz(rho), 0.6, 1e-14);
  EXPECT_NEAR(std::hypot(o.nx(rho), o.nz(rho)), 1.0, 1e-15);
  // Below the axis the normal points down.
  const AxisOffset below = cylinder_offset(box, cyl, 0.095, 0.03);
  EXPECT_NEAR(below.nz(below.dist()), -1.0, 1e-15);
}

TEST_F(PeriodicCylinder, WithinComparesTheDistanceToTheReachAndCallsANaNApart) {
  const AxisOffset o = cylinder_offset(box, cyl, 0.003, 0.046); // 10 mm from the axis
  EXPECT_TRUE(o.within(0.0101));
  EXPECT_FALSE(o.within(0.0099));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cylinder_offset(box, cyl, nan, 0.04).within(1.0));
  EXPECT_FALSE(cylinder_offset(box, cyl, 0.05, nan).within(1.0));
}

TEST_F(PeriodicCylinder, DistanceIsTheSquareRootOfTheSumOfSquaresToTheBit) {
  // dist() keeps the contact law's rounding: sqrt(dx dx + dz dz), not hypot.
  for (const double x : {0.0, 0.0123456789, 0.05, 0.0949, 0.09999})
    for (const double z : {0.0, 0.031, 0.04, 0.0555}) {
      const double dx = box.min_image(0, x - cyl.cx), dz = z - cyl.cz;
      const AxisOffset o = cylinder_offset(box, cyl, x, z);
      EXPECT_EQ(o.dist(), std::sqrt(dx * dx + dz * dz));
      EXPECT_EQ(o.dist_hypot(), std::hypot(dx, dz));
    }
}

} // namespace
} // namespace granlift
