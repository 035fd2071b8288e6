#include "granlift/study/bed.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>
#include <utility>

namespace granlift::study {

double sphere_slab_volume(double zc, double r, double a, double b) {
  const double lo = std::max(a, zc - r) - zc, hi = std::min(b, zc + r) - zc;
  if (hi <= lo)
    return 0.0;
  // ∫ π (r² - s²) ds from lo to hi
  return std::numbers::pi * (r * r * (hi - lo) - (hi * hi * hi - lo * lo * lo) / 3.0);
}

double disc_area_between(double R, double cz, double a, double b) {
  // F(t) = ∫_{-R}^{t} 2 √(R² - s²) ds = R² (asin u + u √(1 - u²)) + π R² / 2, u = t / R.
  const auto F = [R](double t) {
    const double u = std::clamp(t / R, -1.0, 1.0);
    return R * R * (std::asin(u) + u * std::sqrt(1.0 - u * u)) + 0.5 * std::numbers::pi * R * R;
  };
  if (b <= a)
    return 0.0;
  return F(b - cz) - F(a - cz);
}

SolidFractionProfile solid_fraction_profile(const Particles &p, const Box &box,
                                            const std::optional<Cylinder> &cylinder,
                                            std::uint8_t group, double dz) {
  SolidFractionProfile prof;
  prof.z0 = box.lo[2];
  prof.dz = dz;
  const std::size_t nb = std::size_t(std::ceil(box.length(2) / dz));
  std::vector<double> vol(nb, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.group[i] != group)
      continue;
    const double r = p.radius[i], zc = p.z[i];
    const long k0 = std::max(0L, long(std::floor((zc - r - prof.z0) / dz)));
    const long k1 = std::min(long(nb) - 1, long(std::floor((zc + r - prof.z0) / dz)));
    for (long k = k0; k <= k1; ++k) {
      const double a = prof.z0 + double(k) * dz;
      vol[std::size_t(k)] += sphere_slab_volume(zc, r, a, a + dz);
    }
  }
  const double area = box.length(0) * box.length(1);
  prof.phi.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    const double a = prof.z0 + double(k) * dz;
    double free = area * dz;
    if (cylinder)
      free -= box.length(1) * disc_area_between(cylinder->radius, cylinder->cz, a, a + dz);
    prof.phi[k] = free > 1e-3 * area * dz ? vol[k] / free : 0.0;
  }
  return prof;
}

namespace {

// Top of the grains of `group`: a first guess of the surface that needs no bulk value. And the
// lowest top of the columns 2 d wide along x: where the surface is deformed (a heap and a
// trough after a drive), the bulk region must stay below the trough.
std::pair<double, double> grain_tops(const Particles &p, const Box &box, std::uint8_t group,
                                     double d, double floor) {
  double top = floor;
  const int columns = std::max(1, int(std::floor(box.length(0) / (2 * d))));
  std::vector<double> column_top(columns, floor);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] == group) {
      top = std::max(top, p.z[i] + p.radius[i]);
      const int c =
          std::clamp(int(std::floor((box.wrap(0, p.x[i]) - box.lo[0]) / box.length(0) * columns)),
                     0, columns - 1);
      column_top[c] = std::max(column_top[c], p.z[i] + p.radius[i]);
    }
  return {top, *std::min_element(column_top.begin(), column_top.end())};
}

// The highest slab at or above half the bulk value phi, interpolated to the crossing above it.
double half_crossing(const SolidFractionProfile &prof, double phi, double floor, double dz) {
  const double half = 0.5 * phi;
  const std::size_t nb = prof.phi.size();
  for (std::size_t k = nb; k-- > 0;)
    if (prof.phi[k] >= half && prof.z_mid(k) > floor) {
      double s = prof.z_mid(k);
      if (k + 1 < nb && prof.phi[k] > prof.phi[k + 1])
        s += dz * (prof.phi[k] - half) / (prof.phi[k] - prof.phi[k + 1]);
      return s;
    }
  return floor;
}

} // namespace

BedLevels measure_levels(const Particles &p, const Box &box,
                         const std::optional<Cylinder> &cylinder, std::uint8_t group, double d,
                         double floor, double margin) {
  const double dz = d / 8.0;
  const SolidFractionProfile prof = solid_fraction_profile(p, box, cylinder, group, dz);
  BedLevels lv;
  const std::size_t nb = prof.phi.size();
  const auto [top, lowest_top] = grain_tops(p, box, group, d, floor);

  const auto in_cylinder_band = [&](double z) {
    return cylinder && z > cylinder->cz - cylinder->radius - margin &&
           z < cylinder->cz + cylinder->radius + margin;
  };
  const auto bulk_mean = [&](double lo, double hi, bool skip_cylinder) {
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < nb; ++k) {
      const double z = prof.z_mid(k);
      if (z < lo || z > hi || (skip_cylinder && in_cylinder_band(z)))
        continue;
      sum += prof.phi[k];
      ++n;
    }
    return std::pair{n > 0 ? sum / n : 0.0, n};
  };

  // Iterate: bulk value from the current surface estimate, surface from the bulk value.
  double surface = top;
  double phi = 0;
  for (int it = 0; it < 4; ++it) {
    const double lo = floor + margin, hi = std::min(surface, lowest_top - 0.5 * d) - margin;
    auto [m, n] = bulk_mean(lo, hi, true);
    if (n * dz < 2 * d)
      std::tie(m, n) = bulk_mean(lo, hi, false);
    if (n == 0) { // a bed thinner than two margins: use its densest slab
      m = 0;
      for (std::size_t k = 0; k < nb; ++k)
        if (prof.z_mid(k) > floor)
          m = std::max(m, prof.phi[k]);
    }
    phi = m;
    lv.bulk_lo = lo;
    if (phi <= 0) { // no grains of the group: the bed is the floor
      surface = floor;
      break;
    }
    lv.bulk_hi = hi;
    const double s = half_crossing(prof, phi, floor, dz);
    if (std::fabs(s - surface) < 1e-3 * d) {
      surface = s;
      break;
    }
    surface = s;
  }
  lv.surface = surface;
  lv.phi_bulk = phi;
  return lv;
}

} // namespace granlift::study
