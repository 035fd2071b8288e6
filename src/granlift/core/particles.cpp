#include "granlift/core/particles.hpp"

#include <iterator>

#include "granlift/core/material.hpp"

namespace granlift {

namespace {
template <class T> void permute_array(std::vector<T> &a, const std::vector<std::uint32_t> &order,
                                      std::vector<T> &scratch) {
  scratch.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = a[order[k]];
  a.swap(scratch);
}
} // namespace

void Particles::resize(std::size_t n) {
  id.resize(n);
  for (auto *a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius,
                  &density, &inv_mass, &inv_inertia})
    a->resize(n, 0.0);
  group.resize(n, 0);
  species.resize(n, 0);
}

void Particles::push_back(std::int64_t pid, const double pos[3], const double vel[3],
                          const double omega[3], double diameter, double rho,
                          std::uint8_t grp) {
  id.push_back(pid);
  x.push_back(pos[0]);
  y.push_back(pos[1]);
  z.push_back(pos[2]);
  vx.push_back(vel[0]);
  vy.push_back(vel[1]);
  vz.push_back(vel[2]);
  wx.push_back(omega[0]);
  wy.push_back(omega[1]);
  wz.push_back(omega[2]);
  for (auto *a : {&fx, &fy, &fz, &tx, &ty, &tz}) a->push_back(0.0);
  radius.push_back(0.5 * diameter);
  density.push_back(rho);
  const double m = sphere_mass(diameter, rho);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.1 * m * diameter * diameter));
  group.push_back(grp);
  species.push_back(0);
}

void Particles::append(const Particles &o) {
  auto cat = [](auto &a, const auto &b) { a.insert(a.end(), b.begin(), b.end()); };
  cat(id, o.id);
  cat(x, o.x), cat(y, o.y), cat(z, o.z);
  cat(vx, o.vx), cat(vy, o.vy), cat(vz, o.vz);
  cat(wx, o.wx), cat(wy, o.wy), cat(wz, o.wz);
  cat(fx, o.fx), cat(fy, o.fy), cat(fz, o.fz);
  cat(tx, o.tx), cat(ty, o.ty), cat(tz, o.tz);
  cat(radius, o.radius), cat(density, o.density);
  cat(inv_mass, o.inv_mass), cat(inv_inertia, o.inv_inertia);
  cat(group, o.group), cat(species, o.species);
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

void Particles::permute(const std::vector<std::uint32_t> &order) {
  std::vector<double> *const arrays[] = {&x,  &y,  &z,  &vx, &vy,     &vz,      &wx,
                                         &wy, &wz, &fx, &fy, &fz,     &tx,      &ty,
                                         &tz, &radius, &density, &inv_mass, &inv_inertia};
  // The arrays shared out to the threads, each with its own scratch.
#pragma omp parallel
  {
    std::vector<double> sd;
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < std::size(arrays); ++k)
      permute_array(*arrays[k], order, sd);
  }
  std::vector<std::int64_t> si;
  permute_array(id, order, si);
  std::vector<std::uint8_t> su;
  permute_array(group, order, su);
  permute_array(species, order, su);
}

} // namespace granlift
