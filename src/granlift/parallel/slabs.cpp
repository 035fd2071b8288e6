#include "granlift/parallel/slabs.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace granlift::parallel {

Slabs Slabs::make(const Box &box, int columns, int ranks) {
  if (ranks < 1 || columns < ranks)
    throw std::invalid_argument("cannot cut " + std::to_string(columns) + " cell columns into " +
                                std::to_string(ranks) + " slabs of at least one each");
  Slabs s;
  s.box = box;
  const double width = box.length(0) / columns;
  for (int r = 0; r <= ranks; ++r) {
    const long column = long(r) * columns / ranks;
    s.edge.push_back(r == ranks ? box.hi[0] : box.lo[0] + width * double(column));
  }
  return s;
}

int Slabs::owner(double x) const {
  const double w = box.wrap(0, x);
  const auto it = std::upper_bound(edge.begin(), edge.end(), w);
  return std::clamp(int(it - edge.begin()) - 1, 0, ranks() - 1);
}

double Slabs::distance(double x, int r) const {
  const double w = box.wrap(0, x), lo = edge[r], hi = edge[r + 1], L = box.length(0);
  if (w >= lo && w < hi)
    return 0.0;
  // Below the slab or above it, each the shorter way round the periodic box.
  const double below = w < lo ? lo - w : lo + L - w;
  const double above = w >= hi ? w - hi : w + L - hi;
  return std::min(below, above);
}

} // namespace granlift::parallel
