#include "granlift/core/particles.hpp"

#include "granlift/core/material.hpp"

namespace granlift {

void Particles::push_back(std::int64_t pid, const double pos[3], const double vel[3],
                          const double omega[3], double diameter, double rho,
                          std::uint8_t grp) {
  const std::size_t k = size();
  resize(k + 1);
  id[k] = pid;
  x[k] = pos[0], y[k] = pos[1], z[k] = pos[2];
  vx[k] = vel[0], vy[k] = vel[1], vz[k] = vel[2];
  wx[k] = omega[0], wy[k] = omega[1], wz[k] = omega[2];
  radius[k] = 0.5 * diameter;
  density[k] = rho;
  const double m = sphere_mass(diameter, rho);
  inv_mass[k] = 1.0 / m;
  inv_inertia[k] = 1.0 / (0.1 * m * diameter * diameter);
  group[k] = grp;
}

void publish_loads(Particles &p, const std::vector<GrainLoad> &load) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p.fx[i] = load[i].f[0];
    p.fy[i] = load[i].f[1];
    p.fz[i] = load[i].f[2];
    p.tx[i] = load[i].t[0];
    p.ty[i] = load[i].t[1];
    p.tz[i] = load[i].t[2];
  }
}

} // namespace granlift
