#pragma once
// Grains between ranks (docs/mpi.md): migration to the rank whose slab holds them, with
// everything that belongs to them, and the ghost copies a rank needs of its neighbours' grains.
// Every message is the record's rows as its field table packs them (core/record.hpp), so a new
// grain or spring field travels without a change here.
#include <cstddef>
#include <vector>

#include "granlift/core/particles.hpp"
#include "granlift/forces/contact_forces.hpp"
#include "granlift/neighbor/contact_history.hpp"
#include "granlift/parallel/comm.hpp"
#include "granlift/parallel/slabs.hpp"

namespace granlift::parallel {

struct MigrationCount {
  std::size_t sent = 0, received = 0;
};

// Each grain outside this rank's slab goes to the rank that owns it, with its row of every body
// history (`bodies[b]`, rows parallel to the grains; the same number of bodies on every rank)
// and copies of the contact springs in `springs` (sorted by key) that name it. The grains kept
// keep their order; the received ones follow, by source rank, each in its order there.
// `springs` gains the received entries and stays sorted (an entry already here is kept: both
// ranks computed it from the same state). known_zero of every body history is emptied.
MigrationCount migrate(const Comm &comm, const Slabs &slabs, Particles &p,
                       std::vector<BodyHistory> &bodies, std::vector<HistoryEntry> &springs);

// Which owned rows go to which rank as ghosts, fixed from one rebuild to the next; and how many
// ghosts this rank receives from each.
struct GhostPlan {
  std::vector<std::vector<std::uint32_t>> send_rows; // per rank
  std::vector<std::size_t> received;                 // per rank
};

// Copies of the other ranks' grains within `range` of this rank's slab along x (the periodic
// distance), by source rank, each in its order there (every field), and the plan that keeps
// them up to date. On one rank: none.
Particles ghosts(const Comm &comm, const Slabs &slabs, const Particles &owned, double range,
                 GhostPlan &plan);
// The ghosts' motion (position, velocity, spin) from their owners, as of now: what each step
// needs of its neighbours between rebuilds. `ghosts` as `ghosts()` made them.
void update_ghosts(const Comm &comm, const GhostPlan &plan, const Particles &owned,
                   Particles &ghosts);

} // namespace granlift::parallel
