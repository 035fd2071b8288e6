#include "granlift/io/config.hpp"

#include <cmath>
#include <fstream>
#include <iterator>
#include <span>
#include <sstream>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "granlift/io/suggest.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;

struct SectionSchema {
  std::string_view name;
  std::vector<std::string_view> keys;
};

// The one list of valid sections and keys; unknown-key checks and suggestions read it, so a key
// added to the parser below must be added here too.
const std::vector<SectionSchema> &schema() {
  static const std::vector<SectionSchema> s = {
      {"domain", {"x", "y", "z"}},
      {"material", {"diameter", "density", "young", "poisson", "restitution", "friction"}},
      {"time", {"dt", "steps"}},
      {"gravity", {"g"}},
      {"particles", {"file"}},
      {"bottom_wall", {"z", "velocity"}},
      {"cylinder", {"center", "diameter"}},
      {"neighbor", {"skin"}},
      {"output", {"every"}},
  };
  return s;
}

const SectionSchema *find_section(std::string_view name) {
  for (const SectionSchema &s : schema())
    if (s.name == name) return &s;
  return nullptr;
}

bool section_has_key(const SectionSchema &s, std::string_view key) {
  return std::find(s.keys.begin(), s.keys.end(), key) != s.keys.end();
}

std::string join_quoted(const std::vector<std::string> &names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " or " : ", ";
    out += "'" + names[i] + "'";
  }
  return out;
}

// A key that is valid in another section is most likely in the wrong one, so that beats a
// near spelling in its own section.
std::string suggest_key(std::string_view section, std::string_view key) {
  std::vector<std::string> elsewhere;
  for (const SectionSchema &s : schema())
    if (s.name != section && section_has_key(s, key))
      elsewhere.push_back(fmt::format("{}.{}", s.name, key));
  if (!elsewhere.empty()) return fmt::format(" (did you mean {}?)", join_quoted(elsewhere));
  const SectionSchema *s = find_section(section);
  if (s == nullptr) return {};
  const std::string_view near = detail::nearest_name(key, s->keys);
  if (!near.empty()) return fmt::format(" (did you mean '{}.{}'?)", section, near);
  std::string valid;
  for (const std::string_view k : s->keys)
    valid += fmt::format("{}{}", valid.empty() ? "" : ", ", k);
  return fmt::format(" (valid keys in [{}]: {})", section, valid);
}

std::string suggest_section(std::string_view name) {
  std::vector<std::string_view> names;
  for (const SectionSchema &s : schema()) names.push_back(s.name);
  const std::string_view near = detail::nearest_name(name, names);
  if (!near.empty()) return fmt::format(" (did you mean '{}'?)", near);
  std::string valid;
  for (const std::string_view n : names) valid += fmt::format("{}{}", valid.empty() ? "" : ", ", n);
  return fmt::format(" (valid sections: {})", valid);
}

[[noreturn]] void throw_unknown_key(std::string_view section, std::string_view key,
                                    std::string_view context = {}) {
  throw InputError(
      fmt::format("unknown key '{}.{}'{}{}", section, key, context, suggest_key(section, key)));
}

// Root-level keys must all be known sections holding tables, and every key in them known.
void check_known_keys(const toml::table &root) {
  for (const auto &[k, node] : root) {
    const std::string_view name = k.str();
    const SectionSchema *s = find_section(name);
    if (s == nullptr) {
      if (node.is_table())
        throw InputError(fmt::format("unknown section [{}]{}", name, suggest_section(name)));
      std::vector<std::string> owners;
      for (const SectionSchema &c : schema())
        if (section_has_key(c, name)) owners.push_back(fmt::format("{}.{}", c.name, name));
      const std::string hint = owners.empty()
                                   ? suggest_section(name)
                                   : fmt::format(" (did you mean {}?)", join_quoted(owners));
      throw InputError(fmt::format("unknown key '{}'{}", name, hint));
    }
    if (!node.is_table())
      throw InputError(fmt::format("'{}' must be a table (a [{}] section)", name, name));
    for (const auto &[key, value] : *node.as_table())
      if (!section_has_key(*s, key.str())) throw_unknown_key(name, key.str());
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

// Typed access to one section; every error names the full dotted key.
class SectionReader {
public:
  SectionReader(const toml::table &root, std::string_view name)
      : name_(name), table_(root.get_as<toml::table>(name)) {}

  bool present() const { return table_ != nullptr; }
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

  std::string string(std::string_view k) const {
    const toml::node &n = require(k, "a string");
    if (!n.is_string())
      throw InputError(fmt::format("'{}' must be a string, got {}", key(k), describe(n)));
    return n.as_string()->get();
  }

private:
  const toml::node *find(std::string_view k) const { return table_ ? table_->get(k) : nullptr; }

  const toml::node &require(std::string_view k, std::string_view expected = "a number") const {
    const toml::node *n = find(k);
    if (n == nullptr)
      throw InputError(fmt::format("missing required key '{}' ({})", key(k), expected));
    return *n;
  }

  // Integers are accepted where a float is expected: `density = 2500` is what people write.
  double to_number(const toml::node &n, std::string_view k, std::string_view what = {}) const {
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

  std::int64_t to_integer(const toml::node &n, std::string_view k) const {
    if (const auto *i = n.as_integer()) return i->get();
    throw InputError(fmt::format("'{}' must be an integer, got {}", key(k), describe(n)));
  }

  std::string_view name_;
  const toml::table *table_;
};

toml::table parse_toml(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error &e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

void apply_override(toml::table &root, const std::string &ov) {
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
  const SectionSchema *s = find_section(section);
  if (s == nullptr)
    throw InputError(
        fmt::format("unknown section [{}]{}{}", section, context, suggest_section(section)));
  if (!section_has_key(*s, key)) throw_unknown_key(section, key, context);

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
  if (existing == nullptr) existing = &root.insert(section, toml::table{}).first->second;
  toml::table *table = existing->as_table();
  if (table == nullptr)
    throw InputError(fmt::format("'{}' must be a table (a [{}] section)", section, section));
  if (is_value)
    table->insert_or_assign(key, std::move(*parsed.get("v")));
  else
    table->insert_or_assign(key, value);
}

void require(bool ok, const std::string &message) {
  if (!ok) throw InputError(message);
}

void validate(const RunConfig &c) {
  const std::pair<const char *, const std::array<double, 2> *> axes[] = {
      {"x", &c.domain.x}, {"y", &c.domain.y}, {"z", &c.domain.z}};
  for (const auto &[name, range] : axes)
    require((*range)[0] < (*range)[1], fmt::format("'domain.{}' must have lo < hi, got [{}, {}]",
                                                   name, (*range)[0], (*range)[1]));

  const Material &m = c.material;
  require(m.diameter > 0, fmt::format("'material.diameter' must be > 0, got {}", m.diameter));
  require(m.density > 0, fmt::format("'material.density' must be > 0, got {}", m.density));
  require(m.young > 0, fmt::format("'material.young' must be > 0, got {}", m.young));
  require(m.poisson > -1 && m.poisson < 0.5,
          fmt::format("'material.poisson' must lie in (-1, 0.5), got {}", m.poisson));
  require(m.restitution > 0 && m.restitution <= 1,
          fmt::format("'material.restitution' must lie in (0, 1], got {}", m.restitution));
  require(m.friction >= 0, fmt::format("'material.friction' must be >= 0, got {}", m.friction));

  require(c.time.dt > 0, fmt::format("'time.dt' must be > 0, got {}", c.time.dt));
  require(c.time.steps >= 0, fmt::format("'time.steps' must be >= 0, got {}", c.time.steps));
  // A stable explicit DEM step resolves the Rayleigh wave crossing a grain; 0.2 T_R is the
  // customary safe fraction (Li et al. 2005).
  const double t_rayleigh = rayleigh_time(m);
  require(c.time.dt <= 0.2 * t_rayleigh,
          fmt::format("'time.dt' = {} s exceeds 0.2 of the Rayleigh time: 0.2 * {:.4g} s = "
                      "{:.4g} s for this material",
                      c.time.dt, t_rayleigh, 0.2 * t_rayleigh));

  require(c.neighbor.skin >= 0,
          fmt::format("'neighbor.skin' must be >= 0, got {}", c.neighbor.skin));
  require(c.output.every > 0, fmt::format("'output.every' must be > 0, got {}", c.output.every));

  if (c.bottom_wall) {
    const BottomWallConfig &w = *c.bottom_wall;
    require(w.velocity[2] == 0,
            fmt::format("'bottom_wall.velocity' must lie in the wall's plane (z component 0), "
                        "got [{}, {}, {}]",
                        w.velocity[0], w.velocity[1], w.velocity[2]));
    require(w.z >= c.domain.z[0] && w.z < c.domain.z[1],
            fmt::format("'bottom_wall.z' = {} lies outside the domain z range [{}, {})", w.z,
                        c.domain.z[0], c.domain.z[1]));
  }
  if (c.cylinder) {
    const CylinderConfig &cy = *c.cylinder;
    require(cy.diameter > 0, fmt::format("'cylinder.diameter' must be > 0, got {}", cy.diameter));
    require(cy.center[0] >= c.domain.x[0] && cy.center[0] <= c.domain.x[1],
            fmt::format("'cylinder.center' x = {} lies outside the domain x range [{}, {}]",
                        cy.center[0], c.domain.x[0], c.domain.x[1]));
    require(cy.center[1] > c.domain.z[0] && cy.center[1] < c.domain.z[1],
            fmt::format("'cylinder.center' z = {} lies outside the domain z range ({}, {})",
                        cy.center[1], c.domain.z[0], c.domain.z[1]));
  }
}

RunConfig convert(const toml::table &root, const fs::path &base_dir) {
  check_known_keys(root);
  RunConfig c;

  const SectionReader domain(root, "domain");
  c.domain.x = domain.numbers<2>("x", "[lo, hi]");
  c.domain.y = domain.numbers<2>("y", "[lo, hi]");
  c.domain.z = domain.numbers<2>("z", "[lo, hi]");

  const SectionReader mat(root, "material");
  Material &m = c.material;
  m.diameter = mat.number("diameter", m.diameter);
  m.density = mat.number("density", m.density);
  m.young = mat.number("young", m.young);
  m.poisson = mat.number("poisson", m.poisson);
  m.restitution = mat.number("restitution", m.restitution);
  m.friction = mat.number("friction", m.friction);

  const SectionReader time(root, "time");
  c.time.dt = time.number("dt", c.time.dt);
  c.time.steps = time.integer("steps");

  c.gravity = SectionReader(root, "gravity").numbers<3>("g", "[gx, gy, gz]", c.gravity);

  const SectionReader particles(root, "particles");
  const std::string file = particles.string("file");
  if (file.empty()) throw InputError("'particles.file' must not be empty");
  c.particles_file = fs::absolute(base_dir / fs::path(file)).lexically_normal();

  if (const SectionReader wall(root, "bottom_wall"); wall.present()) {
    BottomWallConfig w;
    w.z = wall.number("z");
    w.velocity = wall.numbers<3>("velocity", "[vx, vy, 0]", w.velocity);
    c.bottom_wall = w;
  }
  if (const SectionReader cyl(root, "cylinder"); cyl.present()) {
    CylinderConfig cy;
    cy.center = cyl.numbers<2>("center", "[x, z]");
    cy.diameter = cyl.number("diameter");
    c.cylinder = cy;
  }

  c.neighbor.skin = SectionReader(root, "neighbor").number("skin", 0.0);
  c.output.every = SectionReader(root, "output").integer("every", c.output.every);

  validate(c);
  if (c.neighbor.skin == 0) c.neighbor.skin = 0.1 * c.material.diameter;
  return c;
}

RunConfig parse_impl(std::string_view text, std::string_view source, const fs::path &base_dir,
                     const std::vector<std::string> &overrides) {
  toml::table root = parse_toml(text, source);
  for (const std::string &ov : overrides) apply_override(root, ov);
  return convert(root, base_dir);
}

// Shortest text that reads back to the same double; a trailing ".0" keeps it a TOML float.
std::string format_double(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
  return s;
}

template <std::size_t N> std::string format_array(const std::array<double, N> &a) {
  std::string s = "[";
  for (std::size_t i = 0; i < N; ++i) s += (i ? ", " : "") + format_double(a[i]);
  return s + "]";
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

} // namespace

RunConfig load_run_config(const std::filesystem::path &file,
                          const std::vector<std::string> &overrides) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) throw InputError(fmt::format("config file '{}' not found", file.string()));
  if (fs::is_directory(st))
    throw InputError(fmt::format("config file '{}' is a directory", file.string()));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot open config file '{}'", file.string()));
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw InputError(fmt::format("cannot read config file '{}'", file.string()));
  return parse_impl(text, file.string(), fs::absolute(file).parent_path(), overrides);
}

RunConfig parse_run_config(const std::string &toml_text, const std::filesystem::path &base_dir,
                           const std::vector<std::string> &overrides) {
  return parse_impl(toml_text, "<config>", base_dir, overrides);
}

std::string to_toml(const RunConfig &c) {
  std::string s = "# Resolved run configuration: every key with the value in effect.\n";
  auto out = std::back_inserter(s);
  fmt::format_to(out, "\n[domain]\nx = {}\ny = {}\nz = {}\n", format_array(c.domain.x),
                 format_array(c.domain.y), format_array(c.domain.z));
  const Material &m = c.material;
  fmt::format_to(out,
                 "\n[material]\ndiameter = {}\ndensity = {}\nyoung = {}\npoisson = {}\n"
                 "restitution = {}\nfriction = {}\n",
                 format_double(m.diameter), format_double(m.density), format_double(m.young),
                 format_double(m.poisson), format_double(m.restitution), format_double(m.friction));
  fmt::format_to(out, "\n[time]\ndt = {}\nsteps = {}\n", format_double(c.time.dt), c.time.steps);
  fmt::format_to(out, "\n[gravity]\ng = {}\n", format_array(c.gravity));
  fmt::format_to(out, "\n[particles]\nfile = {}\n", format_string(c.particles_file.string()));
  if (c.bottom_wall)
    fmt::format_to(out, "\n[bottom_wall]\nz = {}\nvelocity = {}\n", format_double(c.bottom_wall->z),
                   format_array(c.bottom_wall->velocity));
  if (c.cylinder)
    fmt::format_to(out, "\n[cylinder]\ncenter = {}\ndiameter = {}\n",
                   format_array(c.cylinder->center), format_double(c.cylinder->diameter));
  fmt::format_to(out, "\n[neighbor]\nskin = {}\n", format_double(c.neighbor.skin));
  fmt::format_to(out, "\n[output]\nevery = {}\n", c.output.every);
  return s;
}

} // namespace granlift
