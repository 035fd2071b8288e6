// The cell grid's point lookups (neighbor/cell_list.hpp), as the overlap check of an input state
// and the study's random insertion use them: the cell of a point, edge cells for points outside
// or NaN, and the distinct cells around a cell, periodic in x and y, cut at the ends in z, on
// grids as narrow as one cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "granlift/neighbor/cell_list.hpp"

namespace granlift {
namespace {

CellGrid grid_of(int nx, int ny, int nz) {
  const double lo[3] = {0.0, 0.0, -1.0}, length[3] = {1.0 * nx, 2.0 * ny, 0.5 * nz};
  const int n[3] = {nx, ny, nz};
  return CellGrid::of_counts(lo, length, n);
}

TEST(CellGrid, CellOfAPointCountsWholeCellsFromTheLowCorner) {
  const CellGrid g = grid_of(4, 3, 5); // cells 1 x 2 x 0.5 from (0, 0, -1)
  int c[3];
  g.coords_of(2.5, 4.1, 0.3, c);
  EXPECT_EQ(c[0], 2);
  EXPECT_EQ(c[1], 2);
  EXPECT_EQ(c[2], 2);
  EXPECT_EQ(g.cell_of(2.5, 4.1, 0.3), (2 * 3 + 2) * 4 + 2); // x fastest, z slowest
  int back[3];
  g.coords(std::uint32_t(g.cell_of(2.5, 4.1, 0.3)), back);
  EXPECT_TRUE(std::equal(c, c + 3, back));
}

TEST(CellGrid, PointsOutsideOrNaNLandInTheEdgeCells) {
  const CellGrid g = grid_of(4, 3, 5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int c[3];
  g.coords_of(-7.0, 1e300, nan, c);
  EXPECT_EQ(c[0], 0);
  EXPECT_EQ(c[1], 2);
  EXPECT_EQ(c[2], 0);
  g.coords_of(inf, -inf, 9.0, c);
  EXPECT_EQ(c[0], 3);
  EXPECT_EQ(c[1], 0);
  EXPECT_EQ(c[2], 4);
}

// Every cell within one of c along each axis (periodic x, y; z cut), as a set.
std::set<std::uint32_t> brute_neighbourhood(const CellGrid &g, const int c[3]) {
  std::set<std::uint32_t> s;
  for (int oz = -1; oz <= 1; ++oz)
    for (int oy = -1; oy <= 1; ++oy)
      for (int ox = -1; ox <= 1; ++ox) {
        const int z = c[2] + oz;
        if (z < 0 || z >= g.n[2])
          continue;
        const int at[3] = {((c[0] + ox) % g.n[0] + g.n[0]) % g.n[0],
                           ((c[1] + oy) % g.n[1] + g.n[1]) % g.n[1], z};
        s.insert(g.index(at));
      }
  return s;
}

TEST(CellGrid, NeighbourhoodHoldsEachCellAroundOnceInAscendingOrder) {
  for (const int nx : {1, 2, 3, 5})
    for (const int ny : {1, 2, 4})
      for (const int nz : {1, 2, 3}) {
        const CellGrid g = grid_of(nx, ny, nz);
        for (std::uint32_t cell = 0; cell < g.count(); ++cell) {
          int c[3];
          g.coords(cell, c);
          std::uint32_t out[27];
          const int count = g.neighbourhood(c, out);
          const std::set<std::uint32_t> want = brute_neighbourhood(g, c);
          ASSERT_EQ(std::size_t(count), want.size()) << nx << ny << nz << " cell " << cell;
          EXPECT_TRUE(std::equal(out, out + count, want.begin()));
        }
      }
}

TEST(CellGrid, NeighbourhoodWrapsAlongXAndYButNotAlongZ) {
  const CellGrid g = grid_of(5, 4, 3);
  const int corner[3] = {0, 0, 0};
  std::uint32_t out[27];
  EXPECT_EQ(g.neighbourhood(corner, out), 18); // the layer below z = 0 does not exist
  const int far[3] = {4, 3, 0};
  EXPECT_TRUE(std::binary_search(out, out + 18, g.index(far))); // across both periodic edges
  const int middle[3] = {2, 1, 1};
  EXPECT_EQ(g.neighbourhood(middle, out), 27);
}

TEST(CellGrid, MakeKeepsCellsAtLeastTheRangeWide) {
  Box box = make_box(1.0, 0.35, 2.0);
  const CellGrid g = CellGrid::make(box, 0.1);
  for (int a = 0; a < 3; ++a)
    EXPECT_GE(g.size[a], 0.1);
  EXPECT_EQ(g.n[0], 10);
  EXPECT_EQ(g.n[1], 3);
  EXPECT_EQ(g.n[2], 20);
  EXPECT_THROW(CellGrid::make(make_box(1.0, 0.25, 1.0), 0.1), std::invalid_argument);
}

} // namespace
} // namespace granlift
