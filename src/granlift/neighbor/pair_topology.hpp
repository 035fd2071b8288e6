#pragma once
// Which grains are pairs: a half Verlet list in CSR form (every pair once, rows in the grains'
// order) with a skin, and the periodic image under which each pair is seen.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/neighbor/cell_list.hpp"

namespace granlift {

// Rows [c k, min(n, (c + 1) k)) of chunk c, for the loops that share rows out in chunks of k.
inline std::pair<std::size_t, std::size_t> row_chunk(std::size_t c, std::size_t k, std::size_t n) {
  return {c * k, std::min(n, (c + 1) * k)};
}

// A run of rows [begin, end): a part's own grains in a box cut over several parts
// (domain.hpp), whose pair list leaves out the pairs between two of its ghosts. By default all.
struct RowRange {
  std::size_t begin = 0, end = std::size_t(-1);
  std::size_t size() const { return end - begin; }
  bool has(std::size_t r) const { return r >= begin && r < end; }
};

struct PairTopology {
  // Pairs of row i are offset[i] .. offset[i+1]-1; each pair appears once (i first).
  std::vector<std::uint32_t> offset;
  std::vector<std::uint32_t> i, j; // members of each pair (i is also the CSR row)
  // Periodic image of j as seen from i: separation = x_i - x_j + shift_x[code] (and y).
  std::vector<std::uint8_t> image;
  double shift_x[9] = {}, shift_y[9] = {};

  std::size_t size() const { return j.size(); }
  std::size_t rows() const { return offset.empty() ? 0 : offset.size() - 1; }

  // List all pairs closer than r_i + r_j + skin with a grain in `rows`. Positions must lie in
  // the box in x and y.
  void build(const Box &box, const CellGrid &grid, const CellList &cells, const double *x,
             const double *y, const double *z, const double *radius, std::size_t n, double skin,
             RowRange rows = {});
};

} // namespace granlift
