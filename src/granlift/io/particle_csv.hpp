#pragma once
// Particle state CSV: header `id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density`, SI units.
#include <filesystem>
#include <string>
#include <string_view>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/core/box.hpp"
#include "granlift/core/particles.hpp"

namespace granlift {

// Read a state file into a fresh particle store (group 0). Columns may come in any order;
// all twelve are required, extra columns are an error. Throws InputError naming file:line
// and column for a missing column, an unparsable or non-finite number, an id outside
// [0, 2^32), a non-positive diameter or density (or one whose mass is not a finite positive
// number), or a duplicate id.
Particles read_particle_csv(const std::filesystem::path &file);
// Same, from the text of a state file; `source` stands for the file name in messages.
Particles parse_particle_csv(std::string_view text, const std::string &source = "<csv>");

// The largest overlap accepted between two grains of an input state, as a fraction of the
// smaller diameter: where the contact law stops describing a contact (kOverlapLimit, half the
// smaller diameter). Every state a healthy run writes passes (the densest contacts in front of
// a dragged cylinder under a heavy lid reach about 0.1 d); more means a bad file (a grain listed
// twice, diameters in the wrong unit) or grains passing through each other.
inline constexpr double kMaxInputOverlap = kOverlapLimit;

// Throws InputError naming the particle id if a centre lies outside the box along z (x, y are
// periodic and get wrapped by the caller) or if any coordinate is non-finite; then checks the
// overlaps (check_particle_overlaps with kMaxInputOverlap).
void check_particles_in_box(const Particles &p, const Box &box);
// Throws InputError naming both ids when two grains overlap (periodic images along x, y
// included) by more than `max_fraction` of the smaller diameter, or naming the id of a grain
// that overlaps its own image (wider than the box along x or y). Expects finite positions
// (check_particles_in_box checks them first).
void check_particle_overlaps(const Particles &p, const Box &box,
                             double max_fraction = kMaxInputOverlap);

// The state as CSV text: full double precision (17 significant digits), rows sorted by id.
std::string particle_csv_text(const Particles &p);
// Write particle_csv_text(p) to `file` atomically (write_file_atomic).
void write_particle_csv(const std::filesystem::path &file, const Particles &p);

} // namespace granlift
