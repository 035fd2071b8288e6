#pragma once
// Particle state CSV: header `id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density`, SI units.
#include <filesystem>
#include <string>

#include "granlift/core/box.hpp"
#include "granlift/core/particles.hpp"

namespace granlift {

// Read a state file into a fresh particle store (group 0). Columns may come in any order;
// all twelve are required, extra columns are an error. Throws InputError naming file:line
// and column for a missing column, an unparsable or non-finite number, a non-positive
// diameter or density, or a duplicate id.
Particles read_particle_csv(const std::filesystem::path &file);

// Throws InputError naming the particle id if a centre lies outside the box along z (x, y are
// periodic and get wrapped by the caller) or if any coordinate is non-finite.
void check_particles_in_box(const Particles &p, const Box &box);

// Write the state, full double precision (17 significant digits), rows sorted by id,
// atomically (temporary file in the same folder, then rename).
void write_particle_csv(const std::filesystem::path &file, const Particles &p);

// Write `text` to `file` atomically (temporary file + rename). Throws std::runtime_error
// naming the file if it cannot be written completely.
void write_file_atomic(const std::filesystem::path &file, const std::string &text);

} // namespace granlift
