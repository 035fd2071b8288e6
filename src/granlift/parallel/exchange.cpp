#include "granlift/parallel/exchange.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <span>
#include <stdexcept>
#include <unordered_map>

#include "granlift/parallel/message.hpp"

namespace granlift::parallel {

namespace {

// The springs naming a grain that leaves, per destination rank.
std::vector<std::vector<HistoryEntry>>
leaving_springs(const std::vector<HistoryEntry> &springs,
                const std::unordered_map<std::int64_t, int> &leaving, int ranks) {
  std::vector<std::vector<HistoryEntry>> out(ranks);
  for (const HistoryEntry &e : springs) {
    const auto [a, b] = ids_of_key(e.key);
    const auto ia = leaving.find(a), ib = leaving.find(b);
    if (ia != leaving.end())
      out[ia->second].push_back(e);
    if (ib != leaving.end() && (ia == leaving.end() || ib->second != ia->second))
      out[ib->second].push_back(e);
  }
  return out;
}

// Rows `rows` of the grains, their body histories and their keys, as one message.
Bytes rows_message(const std::vector<std::uint32_t> &rows, const Particles &p,
                   const std::vector<std::uint64_t> &keys, const std::vector<BodyHistory> &bodies) {
  Bytes out;
  put_grain_rows(out, rows, p, bodies);
  std::vector<std::uint64_t> k(rows.size());
  for (std::size_t n = 0; n < rows.size(); ++n)
    k[n] = keys[rows[n]];
  put_block(out, bytes_of(k));
  return out;
}

// rows_message's rows appended to the grains, body histories and keys.
void append_rows(BlockReader &reader, Particles &p, std::vector<std::uint64_t> &keys,
                 std::vector<BodyHistory> &bodies) {
  take_grain_rows(reader, p, bodies);
  append_values(keys, reader.next());
  if (keys.size() != p.size())
    throw std::runtime_error("a message's order keys do not match its grains");
}

// The rows in the order of their keys (a stable sort: the earlier row first on a tie).
std::vector<std::uint32_t> order_of(const std::vector<std::uint64_t> &keys) {
  std::vector<std::uint32_t> order(keys.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  return order;
}

} // namespace

void put_grain_rows(Bytes &out, const std::vector<std::uint32_t> &rows, const Particles &p,
                    const std::vector<BodyHistory> &bodies) {
  Bytes block;
  pack_rows(p, rows, block);
  put_block(out, block);
  for (const BodyHistory &h : bodies) {
    block.clear();
    pack_rows(h, rows, block);
    put_block(out, block);
  }
}

std::size_t take_grain_rows(BlockReader &reader, Particles &p, std::vector<BodyHistory> &bodies) {
  const std::size_t n = unpack_rows(p, reader.next());
  for (BodyHistory &h : bodies)
    if (unpack_rows(h, reader.next()) != n)
      throw std::runtime_error("a body history message does not match its grains");
  return n;
}

void put_in_key_order(Particles &p, std::vector<std::uint64_t> &keys,
                      std::vector<BodyHistory> &bodies) {
  const std::vector<std::uint32_t> order = order_of(keys);
  permute_grains(p, bodies, order);
  std::vector<std::uint64_t> sorted(keys.size());
  for (std::size_t n = 0; n < order.size(); ++n)
    sorted[n] = keys[order[n]];
  keys.swap(sorted);
}

MigrationCount migrate(const Comm &comm, const std::vector<int> &dest, Particles &p,
                       std::vector<std::uint64_t> &keys, std::vector<BodyHistory> &bodies,
                       std::vector<HistoryEntry> &springs) {
  const int me = comm.rank(), ranks = comm.size();
  if (dest.size() != p.size() || keys.size() != p.size())
    throw std::invalid_argument("migrate: one destination and one key per grain");
  std::vector<std::vector<std::uint32_t>> rows_to(ranks);
  std::vector<std::uint32_t> keep;
  std::unordered_map<std::int64_t, int> leaving;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    (dest[i] == me ? keep : rows_to[dest[i]]).push_back(i);
    if (dest[i] != me)
      leaving.emplace(p.id[i], dest[i]);
  }
  const std::vector<std::vector<HistoryEntry>> springs_to = leaving_springs(springs, leaving, ranks);
  std::vector<Bytes> out(ranks);
  MigrationCount count;
  for (int r = 0; r < ranks; ++r) {
    if (r == me || rows_to[r].empty())
      continue;
    count.sent += rows_to[r].size();
    out[r] = rows_message(rows_to[r], p, keys, bodies);
    put_block(out[r], bytes_of(springs_to[r]));
  }
  const std::vector<Bytes> in = comm.exchange(out);
  permute_grains(p, bodies, keep);
  std::vector<std::uint64_t> kept_keys(keep.size());
  for (std::size_t n = 0; n < keep.size(); ++n)
    kept_keys[n] = keys[keep[n]];
  keys.swap(kept_keys);
  std::vector<HistoryEntry> received;
  for (int r = 0; r < ranks; ++r) {
    if (in[r].empty())
      continue;
    BlockReader reader(in[r]);
    const std::size_t before = p.size();
    append_rows(reader, p, keys, bodies);
    count.received += p.size() - before;
    append_values(received, reader.next());
  }
  put_in_key_order(p, keys, bodies);
  merge_springs(springs, std::move(received));
  return count;
}

Copies copy_rows(const Comm &comm, const std::vector<std::vector<std::uint32_t>> &to,
                 const Particles &p, const std::vector<std::uint64_t> &keys,
                 const std::vector<BodyHistory> &bodies) {
  const int ranks = comm.size();
  std::vector<Bytes> out(ranks);
  for (int r = 0; r < ranks; ++r)
    if (r != comm.rank() && !to[r].empty())
      out[r] = rows_message(to[r], p, keys, bodies);
  const std::vector<Bytes> in = comm.exchange(out);
  Copies c;
  c.bodies.resize(bodies.size());
  for (int r = 0; r < ranks; ++r)
    if (!in[r].empty()) {
      BlockReader reader(in[r]);
      append_rows(reader, c.grains, c.keys, c.bodies);
    }
  put_in_key_order(c.grains, c.keys, c.bodies);
  return c;
}

GhostPlan plan_ghosts(const Comm &comm, const Particles &p,
                      const std::vector<std::vector<std::uint32_t>> &ghosts) {
  const int ranks = comm.size();
  GhostPlan plan;
  plan.recv_rows = ghosts;
  plan.send_rows.assign(ranks, {});
  std::vector<Bytes> out(ranks);
  for (int r = 0; r < ranks; ++r) {
    std::vector<std::int64_t> ids;
    for (const std::uint32_t i : ghosts[r])
      ids.push_back(p.id[i]);
    out[r] = bytes_of(ids);
  }
  const std::vector<Bytes> in = comm.exchange(out);
  std::vector<char> ghost(p.size(), 0);
  for (const auto &rows : ghosts)
    for (const std::uint32_t i : rows)
      ghost[i] = 1;
  std::unordered_map<std::int64_t, std::uint32_t> row_of;  // of this rank's own grains
  for (std::uint32_t i = 0; i < p.size(); ++i)
    if (!ghost[i])
      row_of.emplace(p.id[i], i);
  for (int r = 0; r < ranks; ++r) {
    std::vector<std::int64_t> wanted;
    append_values(wanted, in[r]);
    for (const std::int64_t id : wanted) {
      const auto it = row_of.find(id);
      if (it == row_of.end())
        throw std::runtime_error("rank " + std::to_string(r) + " holds a ghost of grain " +
                                 std::to_string(id) + ", which its owner does not have");
      plan.send_rows[r].push_back(it->second);
    }
  }
  return plan;
}

namespace {

// The fields a ghost's motion changes between rebuilds.
constexpr std::vector<double> Particles::*kMotion[] = {
    &Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy,
    &Particles::vz, &Particles::wx, &Particles::wy, &Particles::wz};

} // namespace

void update_ghosts(const Comm &comm, const GhostPlan &plan, Particles &p) {
  const int ranks = comm.size();
  std::vector<Bytes> out(ranks);
  for (int r = 0; r < ranks; ++r) {
    const std::vector<std::uint32_t> &rows = plan.send_rows[r];
    out[r].resize(rows.size() * std::size(kMotion) * sizeof(double));
    std::byte *at = out[r].data();
    for (const auto member : kMotion)
      for (const std::uint32_t i : rows) {
        std::memcpy(at, &(p.*member)[i], sizeof(double));
        at += sizeof(double);
      }
  }
  std::vector<std::size_t> in_bytes(ranks);
  for (int r = 0; r < ranks; ++r)
    in_bytes[r] = plan.recv_rows[r].size() * std::size(kMotion) * sizeof(double);
  const std::vector<Bytes> in = comm.exchange_sized(out, in_bytes);
  for (int r = 0; r < ranks; ++r) {
    const std::vector<std::uint32_t> &rows = plan.recv_rows[r];
    if (in[r].size() != rows.size() * std::size(kMotion) * sizeof(double))
      throw std::runtime_error("a ghost update does not match the ghosts of its plan");
    const std::byte *at = in[r].data();
    for (const auto member : kMotion)
      for (const std::uint32_t i : rows) {
        std::memcpy(&(p.*member)[i], at, sizeof(double));
        at += sizeof(double);
      }
  }
}

} // namespace granlift::parallel
