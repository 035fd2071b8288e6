#pragma once
// Particle snapshots for ParaView: one HDF5 file per snapshot, snapshots/particles_<step>.h5
// in the run folder, with datasets (rows sorted by id)
//   id (int64), position, velocity, angular_velocity, force (n x 3, SI), diameter, group (uint8)
// and root attributes step, time_s; and an XDMF index beside the folder, snapshots.xdmf, a
// temporal collection of polyvertex grids over every snapshot file (File > Open in ParaView,
// then e.g. the Glyph filter with diameter as scale). Both written atomically.
#include <cstdint>
#include <filesystem>

#include "granlift/core/particles.hpp"

namespace granlift {

// Writes run_dir/snapshots/particles_<step>.h5, then rewrites run_dir/snapshots.xdmf to list
// every snapshot file up to `step` (files of later steps, left by a run that was stopped and
// resumed, are dropped from the index and rewritten when the run gets there again).
void write_particle_snapshot(const std::filesystem::path &run_dir, const Particles &p,
                             std::int64_t step, double time);

} // namespace granlift
