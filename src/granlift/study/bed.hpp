#pragma once
// Measurements of a granular bed for the study protocol (physics.md §3): the horizontally averaged
// solid fraction profile, the height of the free surface and the bulk solid fraction.
// Pure functions of the particle state.
#include <cstdint>
#include <optional>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/geometry/obstacles.hpp"

namespace granlift::study {

// φ(z) averaged over x and y in slabs [z0 + k dz, z0 + (k+1) dz): the exact volume of every
// selected grain inside each slab (sphere-slab intersection) over the slab's volume, less the
// part of the slab that the cylinder (if any) fills.
struct SolidFractionProfile {
  double z0 = 0, dz = 0;
  std::vector<double> phi;
  double z_mid(std::size_t k) const { return z0 + (double(k) + 0.5) * dz; }
};

// Profile of the grains of group `group` over the box's z range.
SolidFractionProfile solid_fraction_profile(const Particles &p, const Box &box,
                                            const std::optional<Cylinder> &cylinder,
                                            std::uint8_t group, double dz);

// Area of the disc of radius R centred at height cz that lies between heights a < b [m^2].
double disc_area_between(double R, double cz, double a, double b);

// Volume of a sphere (centre height zc, radius r) between the planes z = a and z = b [m^3].
double sphere_slab_volume(double zc, double r, double a, double b);

struct BedLevels {
  double surface = 0;              // [m] highest height where φ(z) falls through φ_bulk / 2
  double phi_bulk = 0;             // mean φ(z) of the bulk region
  double bulk_lo = 0, bulk_hi = 0; // the z range that φ_bulk averages (less the cylinder band)
};

// Surface and bulk solid fraction of the grains of `group`. The bulk region starts `margin`
// above `floor` and ends `margin` below the surface (or below the lowest column of a deformed
// surface, columns 2 d wide along x, less d/2); slabs within `margin` of the cylinder's
// top or bottom (if any) are left out unless nothing would be left. `d` sets the slab width
// (d / 8) and the default margins.
BedLevels measure_levels(const Particles &p, const Box &box,
                         const std::optional<Cylinder> &cylinder, std::uint8_t group, double d,
                         double floor, double margin);

} // namespace granlift::study
