#include "granlift/parallel/exchange.hpp"

#include <algorithm>
#include <cstring>
#include <span>
#include <stdexcept>
#include <unordered_map>

namespace granlift::parallel {

namespace {

// A message: blocks of bytes, each preceded by its length.
void put_block(Bytes &out, const Bytes &block) {
  const std::uint64_t n = block.size();
  const auto *b = reinterpret_cast<const std::byte *>(&n);
  out.insert(out.end(), b, b + sizeof n);
  out.insert(out.end(), block.begin(), block.end());
}

class BlockReader {
public:
  explicit BlockReader(const Bytes &in) : in_(in) {}
  std::span<const std::byte> next() {
    std::uint64_t n = 0;
    if (at_ + sizeof n > in_.size())
      throw std::runtime_error("a truncated message between ranks");
    std::memcpy(&n, in_.data() + at_, sizeof n);
    at_ += sizeof n;
    if (n > in_.size() - at_)
      throw std::runtime_error("a truncated message between ranks");
    const std::span<const std::byte> block(in_.data() + at_, n);
    at_ += n;
    return block;
  }

private:
  const Bytes &in_;
  std::size_t at_ = 0;
};

Bytes spring_bytes(const std::vector<HistoryEntry> &s) {
  Bytes b(s.size() * sizeof(HistoryEntry));
  if (!s.empty())
    std::memcpy(b.data(), s.data(), b.size());
  return b;
}

void append_springs(std::vector<HistoryEntry> &out, std::span<const std::byte> b) {
  if (b.size() % sizeof(HistoryEntry) != 0)
    throw std::runtime_error("a malformed spring message between ranks");
  const std::size_t at = out.size();
  out.resize(at + b.size() / sizeof(HistoryEntry));
  if (!b.empty())
    std::memcpy(out.data() + at, b.data(), b.size());
}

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

// `springs` with `more` merged in, sorted by key, each key once (the entry already here kept).
void merge_springs(std::vector<HistoryEntry> &springs, std::vector<HistoryEntry> more) {
  const auto by_key = [](const HistoryEntry &x, const HistoryEntry &y) { return x.key < y.key; };
  std::stable_sort(more.begin(), more.end(), by_key);
  const std::size_t mid = springs.size();
  springs.insert(springs.end(), more.begin(), more.end());
  std::inplace_merge(springs.begin(), springs.begin() + std::ptrdiff_t(mid), springs.end(), by_key);
  springs.erase(std::unique(springs.begin(), springs.end(),
                            [](const HistoryEntry &x, const HistoryEntry &y) { return x.key == y.key; }),
                springs.end());
}

} // namespace

MigrationCount migrate(const Comm &comm, const Slabs &slabs, Particles &p,
                       std::vector<BodyHistory> &bodies, std::vector<HistoryEntry> &springs) {
  const int me = comm.rank(), ranks = comm.size();
  std::vector<std::vector<std::uint32_t>> rows_to(ranks);
  std::vector<std::uint32_t> keep;
  std::unordered_map<std::int64_t, int> leaving;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const int owner = slabs.owner(p.x[i]);
    (owner == me ? keep : rows_to[owner]).push_back(i);
    if (owner != me)
      leaving.emplace(p.id[i], owner);
  }
  const std::vector<std::vector<HistoryEntry>> springs_to = leaving_springs(springs, leaving, ranks);
  std::vector<Bytes> out(ranks);
  MigrationCount count;
  for (int r = 0; r < ranks; ++r) {
    if (r == me || rows_to[r].empty())
      continue;
    count.sent += rows_to[r].size();
    Bytes block;
    pack_rows(p, rows_to[r], block);
    put_block(out[r], block);
    for (const BodyHistory &h : bodies) {
      block.clear();
      pack_rows(h, rows_to[r], block);
      put_block(out[r], block);
    }
    put_block(out[r], spring_bytes(springs_to[r]));
  }
  const std::vector<Bytes> in = comm.exchange(out);
  p.permute(keep);
  for (BodyHistory &h : bodies) {
    permute_fields(h, keep);
    h.known_zero.clear();
  }
  std::vector<HistoryEntry> received;
  for (int r = 0; r < ranks; ++r) {
    if (in[r].empty())
      continue;
    BlockReader reader(in[r]);
    const std::size_t n = unpack_rows(p, reader.next());
    count.received += n;
    for (BodyHistory &h : bodies)
      if (unpack_rows(h, reader.next()) != n)
        throw std::runtime_error("a body history message does not match its grains");
    append_springs(received, reader.next());
  }
  merge_springs(springs, std::move(received));
  return count;
}

Particles ghosts(const Comm &comm, const Slabs &slabs, const Particles &owned, double range,
                 GhostPlan &plan) {
  const int me = comm.rank(), ranks = comm.size();
  plan.send_rows.assign(ranks, {});
  plan.received.assign(ranks, 0);
  for (std::uint32_t i = 0; i < owned.size(); ++i)
    for (int r = 0; r < ranks; ++r)
      if (r != me && slabs.distance(owned.x[i], r) < range)
        plan.send_rows[r].push_back(i);
  std::vector<Bytes> out(ranks);
  for (int r = 0; r < ranks; ++r)
    if (!plan.send_rows[r].empty())
      pack_rows(owned, plan.send_rows[r], out[r]);
  const std::vector<Bytes> in = comm.exchange(out);
  Particles g;
  for (int r = 0; r < ranks; ++r)
    plan.received[r] = unpack_rows(g, in[r]);
  return g;
}

namespace {

// The fields a ghost's motion changes between rebuilds.
constexpr std::vector<double> Particles::*kMotion[] = {
    &Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy,
    &Particles::vz, &Particles::wx, &Particles::wy, &Particles::wz};

} // namespace

void update_ghosts(const Comm &comm, const GhostPlan &plan, const Particles &owned,
                   Particles &ghosts) {
  const int ranks = comm.size();
  std::vector<Bytes> out(ranks);
  for (int r = 0; r < ranks; ++r) {
    const std::vector<std::uint32_t> &rows = plan.send_rows[r];
    out[r].resize(rows.size() * std::size(kMotion) * sizeof(double));
    std::byte *at = out[r].data();
    for (const auto member : kMotion)
      for (const std::uint32_t i : rows) {
        std::memcpy(at, &(owned.*member)[i], sizeof(double));
        at += sizeof(double);
      }
  }
  const std::vector<Bytes> in = comm.exchange(out);
  std::size_t first = 0;
  for (int r = 0; r < ranks; ++r) {
    const std::size_t n = plan.received[r];
    if (in[r].size() != n * std::size(kMotion) * sizeof(double) || first + n > ghosts.size())
      throw std::runtime_error("a ghost update does not match the ghosts of its plan");
    const std::byte *at = in[r].data();
    for (const auto member : kMotion) {
      if (n > 0)
        std::memcpy((ghosts.*member).data() + first, at, n * sizeof(double));
      at += n * sizeof(double);
    }
    first += n;
  }
}

} // namespace granlift::parallel
