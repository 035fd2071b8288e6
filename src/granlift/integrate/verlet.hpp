#pragma once
// Velocity Verlet for translation and rotation (physics.md §2), with the kinematic groups of physics.md §3.
// A step is kick(dt/2), drift(dt), forces, kick(dt/2); the damping forces see the half-step
// velocities, as in LAMMPS and LIGGGHTS.
#include <algorithm>
#include <vector>

#include "granlift/core/particles.hpp"

namespace granlift {

// v += h F/m, w += h T/I for the free degrees of freedom; imposed ones are set to their group's
// values (prescribed: v = group velocity, w = 0; lid: vx, vy imposed, vz free, w = 0).
void kick(Particles &p, const std::vector<Group> &groups, double h);

// What a drift reports: the largest squared displacement from the reference positions (the
// skin test of the pair list) and the largest squared speed it drifted with.
struct DriftStats {
  double moved2 = 0, speed2 = 0;
};
DriftStats max_of(const std::vector<DriftStats> &parts);
inline DriftStats max_of(const DriftStats &a, const DriftStats &b) {
  return {std::max(a.moved2, b.moved2), std::max(a.speed2, b.speed2)};
}

// The first half of a step in one pass: kick(h) then drift(dt).
DriftStats kick_drift(Particles &p, const std::vector<Group> &groups, double h, double dt,
                  const double *ref_x, const double *ref_y, const double *ref_z);
// The closing kick(h) of the previous step with the forces in `load`, then kick_drift with
// the same forces, in one pass: the same bits as publish_loads, kick(h), then kick_drift.
// p.fx .. p.tz are left as they were.
DriftStats kick_kick_drift(Particles &p, const std::vector<Group> &groups, double h, double dt,
                           const double *ref_x, const double *ref_y, const double *ref_z,
                           const std::vector<GrainLoad> &load);
// kick_drift of rows [i0, i1) alone (a step after a look at the state: the closing kick is
// done), the same bits as kick_drift on those rows. With ref_x null the displacements are not
// measured (moved2 stays 0).
DriftStats kick_drift_rows(Particles &p, const std::vector<Group> &groups, double h, double dt,
                           const double *ref_x, const double *ref_y, const double *ref_z,
                           std::size_t i0, std::size_t i1);
// kick_kick_drift of rows [i0, i1) alone (a step that drifts its grains inside the pair pass):
// the same operations on each grain, so the same bits. With ref_x null the displacements are
// not measured (moved2 stays 0).
DriftStats kick_kick_drift_rows(Particles &p, const std::vector<Group> &groups, double h,
                                double dt, const double *ref_x, const double *ref_y,
                                const double *ref_z, const GrainLoad *load, std::size_t i0,
                                std::size_t i1);

} // namespace granlift
