#pragma once
// The messages between ranks: blocks of bytes, each preceded by its length, and the contact
// springs as blocks of HistoryEntry rows (parallel/exchange, parallel/slab_domain).
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <vector>

#include "granlift/neighbor/contact_history.hpp"
#include "granlift/parallel/comm.hpp"

namespace granlift::parallel {

// Appends `block` to `out`, preceded by its length.
void put_block(Bytes &out, std::span<const std::byte> block);

// The blocks of a message, in the order they were put.
class BlockReader {
public:
  explicit BlockReader(const Bytes &in) : in_(in) {}
  // Throws std::runtime_error for a truncated message.
  std::span<const std::byte> next();

private:
  const Bytes &in_;
  std::size_t at_ = 0;
};

// Plain values (ids, order keys, springs) as bytes and back.
template <class T> Bytes bytes_of(const std::vector<T> &v) {
  Bytes b(v.size() * sizeof(T));
  if (!v.empty())
    std::memcpy(b.data(), v.data(), b.size());
  return b;
}
template <class T> void append_values(std::vector<T> &out, std::span<const std::byte> b) {
  if (b.size() % sizeof(T) != 0)
    throw std::runtime_error("a malformed message between ranks");
  const std::size_t at = out.size();
  out.resize(at + b.size() / sizeof(T));
  if (!b.empty())
    std::memcpy(out.data() + at, b.data(), b.size());
}

// `springs` with `more` merged in, sorted by key, each key once (the entry already here kept).
void merge_springs(std::vector<HistoryEntry> &springs, std::vector<HistoryEntry> more);

} // namespace granlift::parallel
