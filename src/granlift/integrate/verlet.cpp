#include "granlift/integrate/verlet.hpp"

#include <algorithm>

namespace granlift {

namespace {
[[gnu::always_inline]] inline void kick_one(Particles &p, const Group &g, std::size_t i, double h) {
  const double hm = h * p.inv_mass[i], hi = h * p.inv_inertia[i];
  switch (g.motion) {
  case Motion::free:
    p.vx[i] += hm * p.fx[i];
    p.vy[i] += hm * p.fy[i];
    p.vz[i] += hm * p.fz[i];
    p.wx[i] += hi * p.tx[i];
    p.wy[i] += hi * p.ty[i];
    p.wz[i] += hi * p.tz[i];
    break;
  case Motion::prescribed:
    p.vx[i] = g.velocity[0];
    p.vy[i] = g.velocity[1];
    p.vz[i] = g.velocity[2];
    p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
    break;
  case Motion::lid:
    p.vx[i] = g.velocity[0];
    p.vy[i] = g.velocity[1];
    p.vz[i] += hm * p.fz[i];
    p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
    break;
  }
}
} // namespace

void kick(Particles &p, const std::vector<Group> &groups, double h) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    kick_one(p, groups[p.group[i]], i, h);
}

double kick_drift(Particles &p, const std::vector<Group> &groups, double h, double dt,
                  const double *ref_x, const double *ref_y, const double *ref_z) {
  const std::size_t n = p.size();
  double worst = 0.0;
#pragma omp parallel for schedule(static) reduction(max : worst)
  for (std::size_t i = 0; i < n; ++i) {
    kick_one(p, groups[p.group[i]], i, h);
    p.x[i] += dt * p.vx[i];
    p.y[i] += dt * p.vy[i];
    p.z[i] += dt * p.vz[i];
    const double dx = p.x[i] - ref_x[i], dy = p.y[i] - ref_y[i], dz = p.z[i] - ref_z[i];
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return worst;
}

} // namespace granlift
