#pragma once
// Particle store: structure of arrays, one entry per grain. Array indices are temporary (the
// store is re-sorted spatially); `id` is the stable global identity.
#include <cstdint>
#include <tuple>
#include <vector>

#include "granlift/core/record.hpp"

namespace granlift {

// How a group of particles moves (physics.md §3).
enum class Motion : std::uint8_t {
  free,        // integrated from forces and torques
  prescribed,  // velocity fully imposed, no rotation (the bottom monolayer)
  lid,         // x,y velocity imposed, z free, rotation held at zero (the heavy lid)
};

struct Group {
  Motion motion = Motion::free;
  double velocity[3] = {0, 0, 0};  // imposed components (all for prescribed, x,y for lid)
  bool gravity = true;
};

// Force and torque on one grain while the force stages sum them: one cache line per grain, so
// that adding a contact to a grain is one load and one store.
struct alignas(64) GrainLoad {
  double f[3], t[3];
  double pad[2];
};

// The grain record; its fields are listed once, in Fields<Particles> below.
struct Particles {
  std::vector<std::int64_t> id;
  std::vector<double> x, y, z;
  std::vector<double> vx, vy, vz;
  std::vector<double> wx, wy, wz;  // angular velocity [rad/s]
  std::vector<double> fx, fy, fz;  // force of the current step [N]
  std::vector<double> tx, ty, tz;  // torque of the current step [N m]
  std::vector<double> radius, density;
  std::vector<double> inv_mass, inv_inertia;  // I = m d^2 / 10 for a solid sphere
  std::vector<std::uint8_t> group;   // index into Simulation::groups
  std::vector<std::uint8_t> species; // index into the contact-coefficient table

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n) { resize_fields(*this, n); }
  // Append one grain; derived quantities (inverse mass and inertia) are filled in.
  void push_back(std::int64_t id, const double pos[3], const double vel[3], const double omega[3],
                 double diameter, double density, std::uint8_t group = 0);
  // Append all grains of `other`.
  void append(const Particles &other) { append_fields(*this, other); }
  // Reorder every per-particle array so that new index k holds old index order[k]
  // (`order` may be shorter than size(): the rest is dropped).
  void permute(const std::vector<std::uint32_t> &order) { permute_fields(*this, order); }
};

template <> struct Fields<Particles> {
  using P = Particles;
  static constexpr auto all = std::tuple{
      Field<P, std::int64_t>{&P::id, {"id", "", "stable global identity"}},
      Field<P, double>{&P::x, {"x", "m", "position"}},
      Field<P, double>{&P::y, {"y", "m", "position"}},
      Field<P, double>{&P::z, {"z", "m", "position"}},
      Field<P, double>{&P::vx, {"vx", "m/s", "velocity"}},
      Field<P, double>{&P::vy, {"vy", "m/s", "velocity"}},
      Field<P, double>{&P::vz, {"vz", "m/s", "velocity"}},
      Field<P, double>{&P::wx, {"wx", "rad/s", "angular velocity"}},
      Field<P, double>{&P::wy, {"wy", "rad/s", "angular velocity"}},
      Field<P, double>{&P::wz, {"wz", "rad/s", "angular velocity"}},
      Field<P, double>{&P::fx, {"fx", "N", "force of the current step"}},
      Field<P, double>{&P::fy, {"fy", "N", "force of the current step"}},
      Field<P, double>{&P::fz, {"fz", "N", "force of the current step"}},
      Field<P, double>{&P::tx, {"tx", "N m", "torque of the current step"}},
      Field<P, double>{&P::ty, {"ty", "N m", "torque of the current step"}},
      Field<P, double>{&P::tz, {"tz", "N m", "torque of the current step"}},
      Field<P, double>{&P::radius, {"radius", "m", "radius"}},
      Field<P, double>{&P::density, {"density", "kg/m^3", "material density"}},
      Field<P, double>{&P::inv_mass, {"inv_mass", "1/kg", "1 / mass"}},
      Field<P, double>{&P::inv_inertia, {"inv_inertia", "1/(kg m^2)", "1 / (m d^2 / 10)"}},
      Field<P, std::uint8_t>{&P::group, {"group", "", "index into Simulation::groups"}},
      Field<P, std::uint8_t>{&P::species, {"species", "", "index into the coefficient table"}},
  };
};

// p.fx .. p.tz from the summed loads.
void publish_loads(Particles &p, const std::vector<GrainLoad> &load);

} // namespace granlift
