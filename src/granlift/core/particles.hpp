#pragma once
// Particle store: structure of arrays, one entry per grain. Array indices are temporary (the
// store is re-sorted spatially); `id` is the stable global identity.
#include <cstdint>
#include <vector>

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
  void resize(std::size_t n);
  // Append one grain; derived quantities (inverse mass and inertia) are filled in.
  void push_back(std::int64_t id, const double pos[3], const double vel[3], const double omega[3],
                 double diameter, double density, std::uint8_t group = 0);
  // Append all grains of `other`.
  void append(const Particles &other);
  // Reorder every per-particle array so that new index k holds old index order[k]
  // (`order` may be shorter than size(): the rest is dropped).
  void permute(const std::vector<std::uint32_t> &order);
};

// p.fx .. p.tz from the summed loads.
void publish_loads(Particles &p, const std::vector<GrainLoad> &load);

} // namespace granlift
