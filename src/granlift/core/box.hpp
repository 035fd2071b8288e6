#pragma once
// Simulation box: periodic along x and y, bounded along z (physics.md §1).
#include <cmath>

namespace granlift {

struct Box {
  double lo[3] = {0, 0, 0};
  double hi[3] = {1, 1, 1};

  double length(int axis) const { return hi[axis] - lo[axis]; }
  // Wrap a coordinate along a periodic axis (0 = x, 1 = y) into [lo, hi).
  double wrap(int axis, double v) const {
    const double L = length(axis);
    double w = v - L * std::floor((v - lo[axis]) / L);
    if (w >= hi[axis])
      w -= L; // floor round-off at the upper edge
    return w;
  }
  // Minimum-image separation along a periodic axis.
  double min_image(int axis, double d) const {
    const double L = length(axis);
    return d - L * std::nearbyint(d / L);
  }
};

// The box [0, lx) x [0, ly) x [0, lz).
inline Box make_box(double lx, double ly, double lz) {
  Box b;
  b.hi[0] = lx;
  b.hi[1] = ly;
  b.hi[2] = lz;
  return b;
}

} // namespace granlift
