#include "granlift/parallel/message.hpp"

#include <algorithm>

namespace granlift::parallel {

void put_block(Bytes &out, std::span<const std::byte> block) {
  const std::uint64_t n = block.size();
  const auto *b = reinterpret_cast<const std::byte *>(&n);
  out.insert(out.end(), b, b + sizeof n);
  out.insert(out.end(), block.begin(), block.end());
}

std::span<const std::byte> BlockReader::next() {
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

void merge_springs(std::vector<HistoryEntry> &springs, std::vector<HistoryEntry> more) {
  const auto by_key = [](const HistoryEntry &x, const HistoryEntry &y) { return x.key < y.key; };
  std::stable_sort(more.begin(), more.end(), by_key);
  const std::size_t mid = springs.size();
  springs.insert(springs.end(), more.begin(), more.end());
  std::inplace_merge(springs.begin(), springs.begin() + std::ptrdiff_t(mid), springs.end(), by_key);
  springs.erase(std::unique(springs.begin(), springs.end(),
                            [](const HistoryEntry &x, const HistoryEntry &y) {
                              return x.key == y.key;
                            }),
                springs.end());
}

} // namespace granlift::parallel
