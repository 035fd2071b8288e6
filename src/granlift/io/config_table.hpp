#pragma once
// One table per config section: each key once, with its storage (a member of the section's
// struct), its default (the struct's own), its bounds, unit and meaning. The schema (valid keys
// and suggestions), reading, the per-key checks, config.resolved.toml and `granlift keys` (the
// README's key tables) all follow from the table. Checks between keys (a box that must hold the
// bed, dt against the Rayleigh time) stay in each config's validate().
// Only io/*config*.cpp include this.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "granlift/io/config_keys.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/toml_util.hpp"

namespace granlift::detail {

// Bounds of a number (of each element of an array), checked on every value read from a file.
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::string_view note; // said after the rule: "(0: no snapshots)"

  bool holds(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string rule() const; // "be > 0", "lie in [0, 0.5)"
};
inline Bounds positive(std::string_view note = {}) { return {0, Bounds{}.hi, true, false, note}; }
inline Bounds at_least(double lo, std::string_view note = {}) {
  return {lo, Bounds{}.hi, false, false, note};
}
// "[)", "(]", "()" or "[]".
inline Bounds in_range(double lo, double hi, std::string_view ends, std::string_view note = {}) {
  return {lo, hi, ends[0] == '(', ends[1] == ')', note};
}

// How a key is required and written.
enum class Need {
  optional, // the struct's default when absent
  required, // an error when absent (a path must also not be empty)
  derived,  // read like optional; written as a comment (another key carries the value)
};

struct FieldInfo {
  std::string_view unit = {};        // "m", "m/s", "" (none)
  std::string_view doc = {};         // the meaning, for `granlift keys` and the README
  Bounds bounds = {};                // per value (per element of an array)
  Need need = Need::optional;
  std::string_view default_doc = {}; // the default when it is not the struct's value ("0.1 d")
};

// An array's shape for its errors: the doc's leading "[...]" ("[lo, hi] along x").
inline std::string_view shape_of(std::string_view doc) {
  return doc.starts_with('[') ? doc.substr(0, doc.find(']') + 1) : std::string_view{};
}

// What reading needs besides the section: relative paths resolve against the config's folder.
struct ReadContext {
  const SectionReader &reader;
  const std::filesystem::path &base_dir;
};

template <class S> struct Field {
  std::string_view key;
  FieldInfo info;
  std::string_view type;                                                  // for `granlift keys`
  std::function<void(const ReadContext &, S &)> read;                     // absent: keeps S's value
  std::function<std::string(const S &)> text;                             // the TOML value
};

// ---- one value of each stored type: reading (with its checks) and its TOML text ----

template <class E> struct EnumNames; // specialised per enum: static constexpr names{{value, "name"}...}
template <> struct EnumNames<ContactLaw> {
  static constexpr std::array<std::pair<ContactLaw, std::string_view>, 2> names{{
      {ContactLaw::hertz_mindlin, "hertz_mindlin"},
      {ContactLaw::linear, "linear"},
  }};
};

void check_bounds(const SectionReader &r, std::string_view key, const Bounds &b, double v,
                  std::string_view element = {});
std::filesystem::path read_path(const ReadContext &c, std::string_view key, Need need);

template <class T> struct ValueIo;
template <> struct ValueIo<double> {
  static constexpr std::string_view type = "number";
  static double read(const ReadContext &c, std::string_view k, const FieldInfo &info) {
    const double v = c.reader.number(k);
    check_bounds(c.reader, k, info.bounds, v);
    return v;
  }
  static std::string text(double v) { return format_double(v); }
};
template <> struct ValueIo<std::int64_t> {
  static constexpr std::string_view type = "integer";
  static std::int64_t read(const ReadContext &c, std::string_view k, const FieldInfo &info) {
    const std::int64_t v = c.reader.integer(k);
    check_bounds(c.reader, k, info.bounds, double(v));
    return v;
  }
  static std::string text(std::int64_t v) { return fmt::format("{}", v); }
};
template <> struct ValueIo<std::uint64_t> {
  static constexpr std::string_view type = "integer >= 0";
  static std::uint64_t read(const ReadContext &c, std::string_view k, const FieldInfo &) {
    const std::int64_t v = c.reader.integer(k);
    check_bounds(c.reader, k, at_least(0), double(v));
    return std::uint64_t(v);
  }
  static std::string text(std::uint64_t v) { return fmt::format("{}", v); }
};
template <> struct ValueIo<bool> {
  static constexpr std::string_view type = "boolean";
  static bool read(const ReadContext &c, std::string_view k, const FieldInfo &) {
    return c.reader.boolean(k, false);
  }
  static std::string text(bool v) { return v ? "true" : "false"; }
};
template <> struct ValueIo<std::string> {
  static constexpr std::string_view type = "string";
  static std::string read(const ReadContext &c, std::string_view k, const FieldInfo &) {
    return c.reader.string(k);
  }
  static std::string text(const std::string &v) { return format_string(v); }
};
template <> struct ValueIo<std::filesystem::path> {
  static constexpr std::string_view type = "path";
  static std::filesystem::path read(const ReadContext &c, std::string_view k,
                                    const FieldInfo &info) {
    return read_path(c, k, info.need);
  }
  static std::string text(const std::filesystem::path &v) { return format_string(v.string()); }
};
template <std::size_t N> struct ValueIo<std::array<double, N>> {
  static constexpr std::string_view type = "array of numbers";
  static std::array<double, N> read(const ReadContext &c, std::string_view k,
                                    const FieldInfo &info) {
    const auto v = c.reader.numbers<N>(k, shape_of(info.doc));
    for (std::size_t i = 0; i < N; ++i)
      check_bounds(c.reader, k, info.bounds, v[i], fmt::format(" element {}", i));
    return v;
  }
  static std::string text(const std::array<double, N> &v) { return format_array(v); }
};
// Whole numbers: `grid = [120, 3, 120]` (120.0 is accepted too).
template <std::size_t N> struct ValueIo<std::array<std::int64_t, N>> {
  static constexpr std::string_view type = "array of integers";
  static std::array<std::int64_t, N> read(const ReadContext &c, std::string_view k,
                                          const FieldInfo &info) {
    const auto v = c.reader.numbers<N>(k, shape_of(info.doc));
    std::array<std::int64_t, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      require(v[i] == std::floor(v[i]), fmt::format("'{}' element {} must be a whole number, got {}",
                                                    c.reader.key(k), i, v[i]));
      check_bounds(c.reader, k, info.bounds, v[i], fmt::format(" element {}", i));
      out[i] = std::int64_t(v[i]);
    }
    return out;
  }
  static std::string text(const std::array<std::int64_t, N> &v) {
    return fmt::format("[{}]", fmt::join(v, ", "));
  }
};
template <> struct ValueIo<std::vector<std::int64_t>> {
  static constexpr std::string_view type = "list of integers";
  static std::vector<std::int64_t> read(const ReadContext &c, std::string_view k,
                                        const FieldInfo &info) {
    std::vector<std::int64_t> v = c.reader.integers(k);
    for (std::size_t i = 0; i < v.size(); ++i)
      check_bounds(c.reader, k, info.bounds, double(v[i]), fmt::format(" element {}", i));
    return v;
  }
  static std::string text(const std::vector<std::int64_t> &v) {
    return fmt::format("[{}]", fmt::join(v, ", "));
  }
};
template <class E>
  requires std::is_enum_v<E>
struct ValueIo<E> {
  static constexpr std::string_view type = "string";
  static E read(const ReadContext &c, std::string_view k, const FieldInfo &) {
    const std::string s = c.reader.string(k);
    std::string names;
    for (std::size_t i = 0; i < EnumNames<E>::names.size(); ++i) {
      const auto &[value, name] = EnumNames<E>::names[i];
      if (s == name)
        return value;
      names += fmt::format("{}\"{}\"", i == 0 ? "" : i + 1 == EnumNames<E>::names.size() ? " or " : ", ",
                           name);
    }
    throw InputError(fmt::format("'{}' must be {}, got \"{}\"", c.reader.key(k), names, s));
  }
  static std::string text(E v) { return format_string(enum_name(v)); }
  static std::string_view enum_name(E v) {
    for (const auto &[value, name] : EnumNames<E>::names)
      if (value == v)
        return name;
    return "?";
  }
};

// A key stored in member `m` of section struct S.
template <class S, class T> Field<S> field(T S::*m, std::string_view key, FieldInfo info) {
  Field<S> f{key, info, ValueIo<T>::type, {}, {}};
  f.read = [m, key, info](const ReadContext &c, S &s) {
    if (info.need == Need::required || c.reader.has(key))
      s.*m = ValueIo<T>::read(c, key, info);
  };
  f.text = [m](const S &s) { return ValueIo<T>::text(s.*m); };
  return f;
}

// ---- sections ----

template <class C> struct Section {
  std::string_view name;
  std::vector<std::string_view> keys;
  std::vector<std::pair<std::string_view, std::string_view>> renamed; // {old key, new key}
  std::function<void(const toml::table &, const std::filesystem::path &, C &)> read;
  std::function<std::string(const C &)> text; // "\n[name]\nkey = value\n...", or "" when absent
  std::vector<ConfigKey> keys_doc;
};

template <class S> std::string section_text(std::string_view name, const std::vector<Field<S>> &fs,
                                            const S &s) {
  std::string out = fmt::format("\n[{}]\n", name);
  for (const Field<S> &f : fs)
    out += fmt::format("{}{} = {}\n", f.info.need == Need::derived ? "# " : "", f.key, f.text(s));
  return out;
}

template <class S> std::vector<ConfigKey> section_docs(std::string_view name,
                                                       const std::vector<Field<S>> &fs,
                                                       bool optional_section) {
  const S defaults{};
  std::vector<ConfigKey> out;
  for (const Field<S> &f : fs) {
    std::string def = fmt::format("`{}`", f.text(defaults));
    if (!f.info.default_doc.empty())
      def = f.info.default_doc;
    else if (f.info.need == Need::required)
      def = optional_section ? "required in the section" : "required";
    out.push_back({std::string(name), std::string(f.key), std::string(f.type), def,
                   std::string(f.info.unit), std::string(f.info.doc)});
  }
  return out;
}

template <class S> void read_fields(const toml::table &root, std::string_view name,
                                    const std::filesystem::path &base, const std::vector<Field<S>> &fs,
                                    S &s) {
  const SectionReader reader(root, name);
  const ReadContext c{reader, base};
  for (const Field<S> &f : fs)
    f.read(c, s);
}

template <class S> std::vector<std::string_view> names_of(const std::vector<Field<S>> &fs) {
  std::vector<std::string_view> out;
  for (const Field<S> &f : fs)
    out.push_back(f.key);
  return out;
}

// Section [name] stored in member `m` of config C.
template <class C, class S>
Section<C> section(std::string_view name, S C::*m, const std::vector<Field<S>> &fs,
                   std::vector<std::pair<std::string_view, std::string_view>> renamed = {}) {
  return {name,
          names_of(fs),
          std::move(renamed),
          [name, m, &fs](const toml::table &root, const std::filesystem::path &base, C &c) {
            read_fields(root, name, base, fs, c.*m);
          },
          [name, m, &fs](const C &c) { return section_text(name, fs, c.*m); },
          section_docs(name, fs, false)};
}
// A section that may be absent altogether ([cylinder], [bottom_wall]).
template <class C, class S>
Section<C> section(std::string_view name, std::optional<S> C::*m, const std::vector<Field<S>> &fs) {
  return {name,
          names_of(fs),
          {},
          [name, m, &fs](const toml::table &root, const std::filesystem::path &base, C &c) {
            if (root.get_as<toml::table>(name) == nullptr)
              return;
            read_fields(root, name, base, fs, (c.*m).emplace());
          },
          [name, m, &fs](const C &c) {
            return (c.*m) ? section_text(name, fs, *(c.*m)) : std::string();
          },
          section_docs(name, fs, true)};
}

template <class C> using Sections = std::vector<Section<C>>;

template <class C> ConfigSchema schema_of(const Sections<C> &sections) {
  ConfigSchema out;
  for (const Section<C> &s : sections)
    out.push_back({s.name, s.keys, s.renamed});
  return out;
}

template <class C>
void read_sections(const toml::table &root, const std::filesystem::path &base,
                   const Sections<C> &sections, C &c) {
  for (const Section<C> &s : sections)
    s.read(root, base, c);
}

template <class C> std::string sections_text(const Sections<C> &sections, const C &c) {
  std::string out;
  for (const Section<C> &s : sections)
    out += s.text(c);
  return out;
}

template <class C> std::vector<ConfigKey> keys_of(const Sections<C> &sections) {
  std::vector<ConfigKey> out;
  for (const Section<C> &s : sections)
    out.insert(out.end(), s.keys_doc.begin(), s.keys_doc.end());
  return out;
}

// The sections both configs share, said once.
const std::vector<Field<Material>> &material_fields();
const std::vector<Field<CheckpointSection>> &checkpoint_fields();
const std::vector<Field<ChecksSection>> &checks_fields();
const std::vector<Field<NeighborConfig>> &neighbor_fields();
Field<TimeConfig> dt_field();
// time.dt_over_rayleigh: dt given as a fraction of the material's Rayleigh time (resolve_dt).
Field<TimeConfig> dt_over_rayleigh_field();
// [output] keys of both configs (their structs differ).
template <class S> Field<S> series_every_field() {
  return field(&S::series_every, "series_every",
               {.doc = "steps between rows of series.csv", .bounds = positive()});
}

} // namespace granlift::detail
