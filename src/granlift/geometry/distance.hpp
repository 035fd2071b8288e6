#pragma once
// Where a point (a grain's centre) lies relative to each rigid body of geometry/obstacles.hpp:
// one function per body, used by the contact law, the overlap checks, the measures and the
// study's set-up alike. Conventions, for every body:
//  - offsets and normals point from the body to the point: the normal is the direction in which
//    the body pushes a grain that touches it;
//  - a gap is the distance from the body's surface to the point along that normal, positive on
//    the grains' side; a grain of radius r overlaps the body by r - gap where that is positive;
//  - along x the body's image is the nearest one across the periodic boundary (Box::min_image);
//    y is the walls' plane and the cylinder's axis, so no y enters.
// Inline: the contact pass (forces/contact_forces.hpp) calls these for every grain every step.
#include <cmath>

#include "granlift/core/box.hpp"
#include "granlift/geometry/obstacles.hpp"

namespace granlift {

// Unit normal of a wall along z: +1 for a bottom (`up`), -1 for a top.
inline double wall_normal_z(const PlaneWall &w) { return w.up ? 1.0 : -1.0; }

// Height of the point over the wall's plane along +z, whichever side the grains are on.
inline double wall_offset(const PlaneWall &w, double z) { return z - w.height; }

// Gap from the wall to the point: wall_normal_z * wall_offset.
inline double wall_gap(const PlaneWall &w, double z) {
  return wall_normal_z(w) * wall_offset(w, z);
}

// Offset (dx, dz) from the cylinder's axis to a point in the xz plane, dx the minimum image.
// The gap is dist() - radius; the contact and overlap tests use the reach radius + r instead
// (overlap reach - dist(), `within(reach)` for a touch) and keep those forms.
struct AxisOffset {
  double dx = 0, dz = 0;

  double dist2() const { return dx * dx + dz * dz; }
  double dist() const { return std::sqrt(dx * dx + dz * dz); }
  // The same length rounded as std::hypot (it may differ from dist() in the last bit).
  double dist_hypot() const { return std::hypot(dx, dz); }
  // Closer than `reach` to the axis, tested on squares (false for a NaN: apart).
  bool within(double reach) const { return dist2() < reach * reach; }
  // Unit normal (nx, nz) = offset / rho, for rho = dist() > 0.
  double nx(double rho) const { return dx / rho; }
  double nz(double rho) const { return dz / rho; }
};

// Minimum-image x offset from the cylinder's axis to a point at x.
inline double cylinder_dx(const Box &box, const Cylinder &c, double x) {
  return box.min_image(0, x - c.cx);
}

inline AxisOffset cylinder_offset(const Box &box, const Cylinder &c, double x, double z) {
  return AxisOffset{cylinder_dx(box, c, x), z - c.cz};
}

} // namespace granlift
