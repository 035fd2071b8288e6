#pragma once
// Rigid boundaries the grains touch, as plain data; distances to them in geometry/distance.hpp.
// Both use the sphere-plane coefficients (physics.md §2, grain-cylinder column of Table I):
// R* = r, m* = m.

namespace granlift {

// Plane z = height with unit normal +z (`up` = true, a bottom) or -z (a top), moving in its
// own plane at (vx, vy).
struct PlaneWall {
  double height = 0;
  bool up = true;
  double vx = 0, vy = 0;
};

// Infinite cylinder with its axis along y through (x, z) = (cx, cz), fixed (physics.md §1). Its image
// in x is taken as the nearest across the periodic boundary.
struct Cylinder {
  double cx = 0, cz = 0;
  double radius = 0;
};

} // namespace granlift
