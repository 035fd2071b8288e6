#pragma once
#include "granlift/core/material.hpp"
// Shared machinery of the TOML configs (`granlift run` and the lift study): a schema of valid
// sections and keys, unknown-key errors with suggestions, `section.key=value` overrides, typed
// access whose every error names the full dotted key, and the writers of the resolved config.
// Only io/*config*.cpp include this; nothing past the config structs sees a TOML node.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"

namespace granlift::detail {

struct SectionSchema {
  std::string_view name;
  std::vector<std::string_view> keys;
  std::vector<std::pair<std::string_view, std::string_view>> renamed; // {old key, new key}
};
using ConfigSchema = std::vector<SectionSchema>;

// Every root key must be a known section holding a table, and every key in it known; errors
// suggest the nearest key (or the section a key belongs to).
void check_known_keys(const toml::table &root, const ConfigSchema &schema);
// Apply one "section.key=value" override (value as TOML, or a bare word taken as a string).
void apply_override(toml::table &root, const std::string &ov, const ConfigSchema &schema);
// Parse TOML text; syntax errors become InputError naming source:line:column.
toml::table parse_toml(std::string_view text, std::string_view source);
// The whole text of a config file; InputError when missing, a folder or unreadable.
std::string read_config_text(const std::filesystem::path &file);
// "string \"x\"", "integer 3", ... for error messages.
std::string describe(const toml::node &n);

// Typed access to one section; every error names the full dotted key.
class SectionReader {
public:
  SectionReader(const toml::table &root, std::string_view name)
      : name_(name), table_(root.get_as<toml::table>(name)) {}

  bool present() const { return table_ != nullptr; }
  bool has(std::string_view k) const { return find(k) != nullptr; }
  std::string key(std::string_view k) const { return fmt::format("{}.{}", name_, k); }

  double number(std::string_view k) const { return to_number(require(k), k); }
  double number(std::string_view k, double fallback) const {
    const toml::node *n = find(k);
    return n ? to_number(*n, k) : fallback;
  }

  template <std::size_t N>
  std::array<double, N> numbers(std::string_view k, std::string_view shape) const {
    return to_numbers<N>(require(k, fmt::format("an array of {} numbers {}", N, shape)), k, shape);
  }
  template <std::size_t N>
  std::array<double, N> numbers(std::string_view k, std::string_view shape,
                                const std::array<double, N> &fallback) const {
    const toml::node *n = find(k);
    return n ? to_numbers<N>(*n, k, shape) : fallback;
  }

  std::int64_t integer(std::string_view k) const { return to_integer(require(k, "an integer"), k); }
  std::int64_t integer(std::string_view k, std::int64_t fallback) const {
    const toml::node *n = find(k);
    return n ? to_integer(*n, k) : fallback;
  }

  std::string string(std::string_view k) const { return to_string(require(k, "a string"), k); }
  std::string string(std::string_view k, const std::string &fallback) const {
    const toml::node *n = find(k);
    return n ? to_string(*n, k) : fallback;
  }

  // A non-empty list of integers.
  std::vector<std::int64_t> integers(std::string_view k) const;

  bool boolean(std::string_view k, bool fallback) const {
    const toml::node *n = find(k);
    if (n == nullptr)
      return fallback;
    if (const auto *b = n->as_boolean())
      return b->get();
    throw InputError(fmt::format("'{}' must be true or false, got {}", key(k), describe(*n)));
  }

private:
  const toml::node *find(std::string_view k) const { return table_ ? table_->get(k) : nullptr; }
  const toml::node &require(std::string_view k, std::string_view expected = "a number") const;
  // Integers are accepted where a float is expected: `density = 2500` is what people write.
  double to_number(const toml::node &n, std::string_view k, std::string_view what = {}) const;
  template <std::size_t N>
  std::array<double, N> to_numbers(const toml::node &n, std::string_view k,
                                   std::string_view shape) const {
    const toml::array *a = n.as_array();
    if (a == nullptr || a->size() != N)
      throw InputError(fmt::format("'{}' must be an array of {} numbers {}, got {}", key(k), N,
                                   shape, describe(n)));
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i)
      out[i] = to_number((*a)[i], k, fmt::format(" element {}", i));
    return out;
  }
  std::int64_t to_integer(const toml::node &n, std::string_view k) const;
  std::string to_string(const toml::node &n, std::string_view k) const;

  std::string_view name_;
  const toml::table *table_;
};

// Shortest text that reads back to the same double; a trailing ".0" keeps it a TOML float.
std::string format_double(double v);
std::string format_string(std::string_view s);
template <std::size_t N> std::string format_array(const std::array<double, N> &a) {
  std::string s = "[";
  for (std::size_t i = 0; i < N; ++i)
    s += (i ? ", " : "") + format_double(a[i]);
  return s + "]";
}

void require(bool ok, const std::string &message); // throws InputError(message) if !ok
// dt at most 0.2 of the material's Rayleigh time (the per-key checks are in the tables).
void validate_dt(const Material &m, double dt);
// time.dt from time.dt_over_rayleigh when that is given (then time.dt must not be); then
// dt_over_rayleigh = dt / T_R either way (the resolved config writes it as a comment).
void resolve_dt(const SectionReader &time, const Material &m, TimeConfig &t);

} // namespace granlift::detail
