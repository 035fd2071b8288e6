#pragma once
// Grains between ranks (docs/mpi.md): migration to the rank that owns them, with everything
// that belongs to them, and the ghost copies a rank holds of its neighbours' grains. Every
// message is the record's rows as its field table packs them (core/record.hpp), so a new grain
// or spring field travels without a change here. Each grain carries an order key (its row in
// the one-process order at the last rebuild), by which the rows that meet on a rank are put in
// order.
#include <cstdint>
#include <vector>

#include "granlift/core/particles.hpp"
#include "granlift/forces/contact_forces.hpp"
#include "granlift/neighbor/contact_history.hpp"
#include "granlift/parallel/comm.hpp"
#include "granlift/parallel/message.hpp"

namespace granlift::parallel {

struct MigrationCount {
  std::size_t sent = 0, received = 0;
};

// Each grain i with dest[i] another rank goes there, with its key, its row of every body
// history (`bodies[b]`, rows parallel to the grains; the same number of bodies on every rank)
// and copies of the contact springs in `springs` (sorted by key) that name it. The grains kept
// and those received are then put in the order of their keys (kept ones first on a tie).
// `springs` gains the received entries and stays sorted (an entry already here is kept: both
// ranks computed it from the same state). known_zero of every body history is emptied.
MigrationCount migrate(const Comm &comm, const std::vector<int> &dest, Particles &p,
                       std::vector<std::uint64_t> &keys, std::vector<BodyHistory> &bodies,
                       std::vector<HistoryEntry> &springs);

// Copies of rows of `p` for other ranks: to[r] the rows rank r gets (none for this rank).
// Returns what this rank gets, in the order of their keys: the grains (every field), their keys
// and their rows of every body history.
struct Copies {
  Particles grains;
  std::vector<std::uint64_t> keys;
  std::vector<BodyHistory> bodies;
};
Copies copy_rows(const Comm &comm, const std::vector<std::vector<std::uint32_t>> &to,
                 const Particles &p, const std::vector<std::uint64_t> &keys,
                 const std::vector<BodyHistory> &bodies);

// Rows `rows` of the grains and of every body history appended to a message, as grains travel;
// and such rows taken from a message, appended to `p` and `bodies` (how many; throws
// std::runtime_error for rows that do not match).
void put_grain_rows(Bytes &out, const std::vector<std::uint32_t> &rows, const Particles &p,
                    const std::vector<BodyHistory> &bodies);
std::size_t take_grain_rows(BlockReader &reader, Particles &p, std::vector<BodyHistory> &bodies);

// The grains, their keys and body-history rows put in the order of the keys (a stable sort).
void put_in_key_order(Particles &p, std::vector<std::uint64_t> &keys,
                      std::vector<BodyHistory> &bodies);

// Between rebuilds, which rows of one rank's arrays go to which rank and which rows receive:
// send_rows[r] of this rank's own grains, in the order that rank's recv_rows[this] lists their
// ghosts.
struct GhostPlan {
  std::vector<std::vector<std::uint32_t>> send_rows, recv_rows; // per rank
};
// The plan from the ghost rows alone: ghosts[r], the rows here whose grain rank r owns. Each
// owner learns which of its grains are wanted by id (one exchange). Throws std::runtime_error if
// a rank asks for a grain its owner does not hold.
GhostPlan plan_ghosts(const Comm &comm, const Particles &p,
                      const std::vector<std::vector<std::uint32_t>> &ghosts);
// The ghosts' motion (position, velocity, spin: 9 doubles a grain) from their owners, as of
// now: what each step needs of its neighbours between rebuilds.
void update_ghosts(const Comm &comm, const GhostPlan &plan, Particles &p);

} // namespace granlift::parallel
