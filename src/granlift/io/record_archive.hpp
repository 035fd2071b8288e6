#pragma once
// A record (core/record.hpp) in an Archive: each field an entry named prefix + field name.
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "granlift/core/record.hpp"
#include "granlift/io/archive.hpp"

namespace granlift {

// The entry `name` as a vector of T.
template <class T> std::vector<T> get_as(const Archive &a, const std::string &name);
template <> inline std::vector<double> get_as(const Archive &a, const std::string &n) {
  return a.doubles(n);
}
template <> inline std::vector<std::int64_t> get_as(const Archive &a, const std::string &n) {
  return a.int64s(n);
}
template <> inline std::vector<std::uint32_t> get_as(const Archive &a, const std::string &n) {
  return a.uint32s(n);
}
template <> inline std::vector<std::uint8_t> get_as(const Archive &a, const std::string &n) {
  return a.bytes(n);
}

// Every field of a record as the entry prefix + name.
template <class R> void put_fields(Archive &a, const std::string &prefix, const R &r) {
  for_each_field(r, [&](const FieldInfo &f, const auto &v) { a.put(prefix + f.name, v); });
}

// Every field of a record from its entry; all must have one length, which is returned. A field
// added later (FieldInfo::added_later) without its entry, in an earlier version's archive, is
// zeros.
template <class R>
std::size_t get_fields(const Archive &a, const std::string &prefix, R &r, const char *what) {
  std::size_t n = 0;
  bool first = true;
  for_each_field(r, [&](const FieldInfo &f, auto &v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    if (f.added_later && !first && !a.has(prefix + f.name)) {
      v.assign(n, T(0));
      return;
    }
    v = get_as<T>(a, prefix + f.name);
    if (first)
      n = v.size(), first = false;
    if (v.size() != n)
      throw std::runtime_error(std::string("checkpoint ") + what + " array '" + f.name +
                               "' has the wrong length");
  });
  return n;
}

} // namespace granlift
