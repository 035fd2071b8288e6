#include "granlift/io/toml_util.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <utility>

#include "granlift/io/suggest.hpp"

namespace granlift::detail {

namespace {

namespace fs = std::filesystem;

const SectionSchema *find_section(const ConfigSchema &schema, std::string_view name) {
  for (const SectionSchema &s : schema)
    if (s.name == name)
      return &s;
  return nullptr;
}

bool section_has_key(const SectionSchema &s, std::string_view key) {
  return std::find(s.keys.begin(), s.keys.end(), key) != s.keys.end();
}

std::string join_quoted(const std::vector<std::string> &names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0)
      out += i + 1 == names.size() ? " or " : ", ";
    out += "'" + names[i] + "'";
  }
  return out;
}

// A key that is valid in another section is most likely in the wrong one, so that beats a
// near spelling in its own section.
std::string suggest_key(const ConfigSchema &schema, std::string_view section,
                        std::string_view key) {
  std::vector<std::string> elsewhere;
  for (const SectionSchema &s : schema)
    if (s.name != section && section_has_key(s, key))
      elsewhere.push_back(fmt::format("{}.{}", s.name, key));
  if (!elsewhere.empty())
    return fmt::format(" (did you mean {}?)", join_quoted(elsewhere));
  const SectionSchema *s = find_section(schema, section);
  if (s == nullptr)
    return {};
  const std::string_view near = nearest_name(key, s->keys);
  if (!near.empty())
    return fmt::format(" (did you mean '{}.{}'?)", section, near);
  std::string valid;
  for (const std::string_view k : s->keys)
    valid += fmt::format("{}{}", valid.empty() ? "" : ", ", k);
  return fmt::format(" (valid keys in [{}]: {})", section, valid);
}

std::string suggest_section(const ConfigSchema &schema, std::string_view name) {
  std::vector<std::string_view> names;
  for (const SectionSchema &s : schema)
    names.push_back(s.name);
  const std::string_view near = nearest_name(name, names);
  if (!near.empty())
    return fmt::format(" (did you mean '{}'?)", near);
  std::string valid;
  for (const std::string_view n : names)
    valid += fmt::format("{}{}", valid.empty() ? "" : ", ", n);
  return fmt::format(" (valid sections: {})", valid);
}

[[noreturn]] void throw_unknown_key(const ConfigSchema &schema, std::string_view section,
                                    std::string_view key, std::string_view context = {}) {
  throw InputError(fmt::format("unknown key '{}.{}'{}{}", section, key, context,
                               suggest_key(schema, section, key)));
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos)
    return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

} // namespace

void check_known_keys(const toml::table &root, const ConfigSchema &schema) {
  for (const auto &[k, node] : root) {
    const std::string_view name = k.str();
    const SectionSchema *s = find_section(schema, name);
    if (s == nullptr) {
      if (node.is_table())
        throw InputError(
            fmt::format("unknown section [{}]{}", name, suggest_section(schema, name)));
      std::vector<std::string> owners;
      for (const SectionSchema &c : schema)
        if (section_has_key(c, name))
          owners.push_back(fmt::format("{}.{}", c.name, name));
      const std::string hint = owners.empty()
                                   ? suggest_section(schema, name)
                                   : fmt::format(" (did you mean {}?)", join_quoted(owners));
      throw InputError(fmt::format("unknown key '{}'{}", name, hint));
    }
    if (!node.is_table())
      throw InputError(fmt::format("'{}' must be a table (a [{}] section)", name, name));
    for (const auto &[key, value] : *node.as_table())
      if (!section_has_key(*s, key.str()))
        throw_unknown_key(schema, name, key.str());
  }
}

std::string describe(const toml::node &n) {
  switch (n.type()) {
  case toml::node_type::string:
    return fmt::format("string \"{}\"", n.as_string()->get());
  case toml::node_type::integer:
    return fmt::format("integer {}", n.as_integer()->get());
  case toml::node_type::floating_point:
    return fmt::format("floating-point {}", n.as_floating_point()->get());
  case toml::node_type::boolean:
    return fmt::format("boolean {}", n.as_boolean()->get());
  case toml::node_type::array:
    return fmt::format("array of {} element{}", n.as_array()->size(),
                       n.as_array()->size() == 1 ? "" : "s");
  case toml::node_type::table:
    return "table";
  case toml::node_type::date:
    return "date";
  case toml::node_type::time:
    return "time";
  case toml::node_type::date_time:
    return "date-time";
  default:
    return "nothing";
  }
}

const toml::node &SectionReader::require(std::string_view k, std::string_view expected) const {
  const toml::node *n = find(k);
  if (n == nullptr)
    throw InputError(fmt::format("missing required key '{}' ({})", key(k), expected));
  return *n;
}

double SectionReader::to_number(const toml::node &n, std::string_view k,
                                std::string_view what) const {
  double v = 0;
  if (const auto *i = n.as_integer())
    v = static_cast<double>(i->get());
  else if (const auto *f = n.as_floating_point())
    v = f->get();
  else
    throw InputError(fmt::format("'{}'{} must be a number, got {}", key(k), what, describe(n)));
  if (!std::isfinite(v))
    throw InputError(fmt::format("'{}'{} must be a finite number, got {}", key(k), what, v));
  return v;
}

std::int64_t SectionReader::to_integer(const toml::node &n, std::string_view k) const {
  if (const auto *i = n.as_integer())
    return i->get();
  throw InputError(fmt::format("'{}' must be an integer, got {}", key(k), describe(n)));
}

std::string SectionReader::to_string(const toml::node &n, std::string_view k) const {
  if (!n.is_string())
    throw InputError(fmt::format("'{}' must be a string, got {}", key(k), describe(n)));
  return n.as_string()->get();
}

toml::table parse_toml(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error &e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

std::string read_config_text(const std::filesystem::path &file) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st))
    throw InputError(fmt::format("config file '{}' not found", file.string()));
  if (fs::is_directory(st))
    throw InputError(fmt::format("config file '{}' is a directory", file.string()));
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("cannot open config file '{}'", file.string()));
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad())
    throw InputError(fmt::format("cannot read config file '{}'", file.string()));
  return text;
}

void apply_override(toml::table &root, const std::string &ov, const ConfigSchema &schema) {
  const auto eq = ov.find('=');
  if (eq == std::string::npos)
    throw InputError(fmt::format("malformed override '{}': expected section.key=value", ov));
  const std::string_view full = trim(std::string_view(ov).substr(0, eq));
  const std::string value(trim(std::string_view(ov).substr(eq + 1)));
  const auto dot = full.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == full.size())
    throw InputError(fmt::format("malformed override '{}': expected section.key=value", ov));
  const std::string_view section = full.substr(0, dot);
  const std::string_view key = full.substr(dot + 1);

  const std::string context = fmt::format(" in override '{}'", ov);
  const SectionSchema *s = find_section(schema, section);
  if (s == nullptr)
    throw InputError(fmt::format("unknown section [{}]{}{}", section, context,
                                 suggest_section(schema, section)));
  if (!section_has_key(*s, key))
    throw_unknown_key(schema, section, key, context);

  // A bare word such as a file name is not valid TOML; taking it as a string spares the user
  // shell-quoting a TOML string.
  toml::table parsed;
  bool is_value = false;
  try {
    parsed = toml::parse("v = " + value);
    is_value = parsed.size() == 1 && parsed.contains("v");
  } catch (const toml::parse_error &) {
  }

  toml::node *existing = root.get(section);
  if (existing == nullptr)
    existing = &root.insert(section, toml::table{}).first->second;
  toml::table *table = existing->as_table();
  if (table == nullptr)
    throw InputError(fmt::format("'{}' must be a table (a [{}] section)", section, section));
  if (is_value)
    table->insert_or_assign(key, std::move(*parsed.get("v")));
  else
    table->insert_or_assign(key, value);
}

std::string format_double(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEni") == std::string::npos)
    s += ".0";
  return s;
}

std::string format_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    switch (ch) {
    case '"':
      out += "\\\"";
      break;
    case '\\':
      out += "\\\\";
      break;
    case '\n':
      out += "\\n";
      break;
    case '\t':
      out += "\\t";
      break;
    case '\r':
      out += "\\r";
      break;
    default:
      if (u < 0x20 || u == 0x7f)
        out += fmt::format("\\u{:04X}", u);
      else
        out += ch;
    }
  }
  return out + "\"";
}

void require(bool ok, const std::string &message) {
  if (!ok)
    throw InputError(message);
}

Material read_material(const toml::table &root) {
  const SectionReader mat(root, "material");
  Material m;
  m.diameter = mat.number("diameter", m.diameter);
  m.density = mat.number("density", m.density);
  m.young = mat.number("young", m.young);
  m.poisson = mat.number("poisson", m.poisson);
  m.restitution = mat.number("restitution", m.restitution);
  m.friction = mat.number("friction", m.friction);
  return m;
}

void validate_material_and_dt(const Material &m, double dt) {
  require(m.diameter > 0, fmt::format("'material.diameter' must be > 0, got {}", m.diameter));
  require(m.density > 0, fmt::format("'material.density' must be > 0, got {}", m.density));
  require(m.young > 0, fmt::format("'material.young' must be > 0, got {}", m.young));
  require(m.poisson > -1 && m.poisson < 0.5,
          fmt::format("'material.poisson' must lie in (-1, 0.5), got {}", m.poisson));
  require(m.restitution > 0 && m.restitution <= 1,
          fmt::format("'material.restitution' must lie in (0, 1], got {}", m.restitution));
  require(m.friction >= 0, fmt::format("'material.friction' must be >= 0, got {}", m.friction));
  require(dt > 0, fmt::format("'time.dt' must be > 0, got {}", dt));
  // A stable explicit DEM step resolves the Rayleigh wave crossing a grain; 0.2 T_R is the
  // customary safe fraction (Li et al. 2005).
  const double t_rayleigh = rayleigh_time(m);
  require(dt <= 0.2 * t_rayleigh,
          fmt::format("'time.dt' = {} s exceeds 0.2 of the Rayleigh time: 0.2 * {:.4g} s = "
                      "{:.4g} s for this material",
                      dt, t_rayleigh, 0.2 * t_rayleigh));
}

std::string material_toml(const Material &m) {
  return fmt::format("\n[material]\ndiameter = {}\ndensity = {}\nyoung = {}\npoisson = {}\n"
                     "restitution = {}\nfriction = {}\n",
                     format_double(m.diameter), format_double(m.density), format_double(m.young),
                     format_double(m.poisson), format_double(m.restitution),
                     format_double(m.friction));
}

} // namespace granlift::detail
