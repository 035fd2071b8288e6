#include "granlift/io/toml_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <utility>

#include "granlift/io/errors.hpp"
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
  if (const SectionSchema *s = find_section(schema, section))
    for (const auto &[old_key, new_key] : s->renamed)
      if (old_key == key)
        return fmt::format(" (renamed '{}.{}': both configs use that name)", section, new_key);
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

// toml++ 3.3 (Debian 12) classifies code points as whitespace or not with a table whose gaps
// end in __builtin_unreachable (toml++ issues #190 and #295, fixed upstream after 3.4): for
// U+00A1..U+0499, U+2C8E..U+3087 and U+FEDA..U+FEFE it is undefined behaviour, not a parse
// error, wherever the parser asks (at structural positions, in values it is reading, after a
// line-ending backslash, ...). The same test as the library's:
bool trips_toml_whitespace_table(char32_t c) {
  if (c < 0xA0 || c > 0xFEFF || c == 0xA0 || c == 0x3000 || c == 0xFEFF)
    return false;
  const std::uint64_t index = (std::uint64_t(c) - 0xA0) / 0x3FA;
  if ((std::uint64_t(1) << index) & 0x7FFFFFFFFFFFF75Eull)
    return false;
  return index != 0x05 && index != 0x07;
}

// The length of the well-formed UTF-8 sequence at t[i] and its code point, or 0 when the bytes
// there are not one (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF; the same
// sequences toml++'s decoder accepts).
std::size_t utf8_sequence(std::string_view t, std::size_t i, char32_t &c) {
  const auto at = [&](std::size_t k) {
    return i + k < t.size() ? static_cast<unsigned char>(t[i + k]) : 0u;
  };
  const unsigned b = at(0);
  const auto cont = [&](std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) {
    return at(k) >= lo && at(k) <= hi;
  };
  std::size_t n = 0;
  if (b < 0x80)
    n = 1;
  else if (b >= 0xC2 && b <= 0xDF && cont(1))
    n = 2;
  else if (b == 0xE0 && cont(1, 0xA0) && cont(2))
    n = 3;
  else if (((b >= 0xE1 && b <= 0xEC) || b == 0xEE || b == 0xEF) && cont(1) && cont(2))
    n = 3;
  else if (b == 0xED && cont(1, 0x80, 0x9F) && cont(2))
    n = 3;
  else if (b == 0xF0 && cont(1, 0x90) && cont(2) && cont(3))
    n = 4;
  else if (b >= 0xF1 && b <= 0xF3 && cont(1) && cont(2) && cont(3))
    n = 4;
  else if (b == 0xF4 && cont(1, 0x80, 0x8F) && cont(2) && cont(3))
    n = 4;
  if (n == 0)
    return 0;
  c = n == 1 ? b : b & (0xFF >> (n + 1));
  for (std::size_t k = 1; k < n; ++k)
    c = (c << 6) | (at(k) & 0x3F);
  return n;
}

bool valid_utf8(std::string_view t) {
  char32_t c = 0;
  for (std::size_t i = 0; i < t.size();) {
    const std::size_t n = utf8_sequence(t, i, c);
    if (n == 0)
      return false;
    i += n;
  }
  return true;
}

class SafeText {
public:
  SafeText(std::string_view t, std::string_view source) : t_(t), source_(source) {
    out_.reserve(t.size());
  }

  std::string run() {
    if (t_.starts_with("\xEF\xBB\xBF")) { // the BOM toml++ skips
      out_ += t_.substr(0, 3);
      i_ = 3;
    }
    while (i_ < t_.size()) {
      const char c = t_[i_];
      if (newline_at(i_))
        copy_newline();
      else if (c == '#')
        copy_comment();
      else if (c == '"' || c == '\'')
        copy_string(c);
      else if (byte(i_) >= 0x80)
        fail("unexpected non-ASCII character outside a string or comment");
      else
        out_ += t_[i_++];
    }
    return std::move(out_);
  }

private:
  [[noreturn]] void fail(std::string_view what) const {
    std::size_t column = 1;
    for (std::size_t k = line_start_; k < i_ && k < t_.size(); ++k)
      if ((static_cast<unsigned char>(t_[k]) & 0xC0) != 0x80)
        ++column;
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source_, line_, column, what));
  }
  unsigned byte(std::size_t k) const { return static_cast<unsigned char>(t_[k]); }
  bool newline_at(std::size_t k) const {
    return k < t_.size() &&
           (t_[k] == '\n' || (t_[k] == '\r' && k + 1 < t_.size() && t_[k + 1] == '\n'));
  }
  void copy_newline() {
    if (t_[i_] == '\r')
      out_ += t_[i_++];
    out_ += t_[i_++];
    ++line_;
    line_start_ = i_;
  }
  std::size_t run_of(std::size_t k, char q) const {
    std::size_t n = 0;
    while (k + n < t_.size() && t_[k + n] == q)
      ++n;
    return n;
  }
  // One non-ASCII character inside a string or comment (`kind`: '#', '"' or '\''); a malformed
  // byte goes through as it is, for toml++ to report.
  void copy_non_ascii(char kind) {
    char32_t c = 0;
    const std::size_t n = std::max<std::size_t>(1, utf8_sequence(t_, i_, c));
    if (n == 1 || !trips_toml_whitespace_table(c))
      out_.append(t_.substr(i_, n));
    else if (kind == '#')
      out_ += '?';
    else if (kind == '"')
      out_ += fmt::format("\\u{:04X}", std::uint32_t(c));
    else
      fail(fmt::format("U+{:04X} in a 'literal string' is not supported by this build's TOML "
                       "parser (toml++ 3.3); write the string in double quotes with \\u{:04X}",
                       std::uint32_t(c), std::uint32_t(c)));
    i_ += n;
  }
  void copy_comment() {
    while (i_ < t_.size() && !newline_at(i_)) {
      if (byte(i_) >= 0x80)
        copy_non_ascii('#');
      else
        out_ += t_[i_++];
    }
  }
  // A string opened by quote `q` at i_, through its closing quotes.
  void copy_string(char q) {
    const bool multi = run_of(i_, q) >= 3;
    const std::size_t open = multi ? 3 : 1;
    out_.append(t_.substr(i_, open));
    i_ += open;
    while (i_ < t_.size()) {
      if (t_[i_] == q) {
        // A run of 3 to 5 quotes closes a multi-line string (up to two are content).
        const std::size_t n = multi ? run_of(i_, q) : 1;
        const std::size_t take = multi ? std::min<std::size_t>(n, 5) : 1;
        out_.append(t_.substr(i_, take));
        i_ += take;
        if (!multi || n >= 3)
          return;
      } else if (newline_at(i_)) {
        if (!multi)
          return; // unterminated: toml++ reports it
        copy_newline();
      } else if (q == '"' && t_[i_] == '\\') {
        copy_escape();
      } else if (byte(i_) >= 0x80) {
        copy_non_ascii(q);
      } else {
        out_ += t_[i_++];
      }
    }
  }
  void copy_escape() {
    out_ += t_[i_++];
    if (i_ < t_.size() && byte(i_) >= 0x80)
      fail("invalid escape sequence (escapes are \\b \\t \\n \\f \\r \\\" \\\\ \\uXXXX "
           "\\UXXXXXXXX)");
    if (i_ < t_.size() && !newline_at(i_))
      out_ += t_[i_++]; // an escaped quote does not close
  }

  std::string_view t_, source_;
  std::string out_;
  std::size_t i_ = 0, line_ = 1, line_start_ = 0;
};

// The text handed to toml++, with none of those code points left in it: in comments each
// becomes '?' (columns stay the same), in "basic strings" a \uXXXX escape (the same value);
// in 'literal strings' (no escapes) and outside strings and comments (where valid TOML is
// ASCII: TOML 1.0 bare keys are [A-Za-z0-9_-]) any non-ASCII character is an InputError. Strings
// and comments are found as TOML delimits them; where a broken document fools that, the worst
// outcome is an InputError, never a table code point reaching the library. Lines never move.
std::string toml_safe_text(std::string_view t, std::string_view source) {
  return SafeText(t, source).run();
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
  if (n == nullptr && table_ == nullptr)
    throw InputError(
        fmt::format("missing required section [{}] (with key '{}': {})", name_, key(k), expected));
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

std::vector<std::int64_t> SectionReader::integers(std::string_view k) const {
  const toml::node &n = require(k, "a non-empty list of integers");
  const toml::array *a = n.as_array();
  if (a == nullptr || a->empty() || !a->is_homogeneous(toml::node_type::integer))
    throw InputError(
        fmt::format("'{}' must be a non-empty list of integers, got {}", key(k), describe(n)));
  std::vector<std::int64_t> out;
  for (const toml::node &e : *a)
    out.push_back(e.as_integer()->get());
  return out;
}

std::string SectionReader::to_string(const toml::node &n, std::string_view k) const {
  if (!n.is_string())
    throw InputError(fmt::format("'{}' must be a string, got {}", key(k), describe(n)));
  return n.as_string()->get();
}

toml::table parse_toml(std::string_view text, std::string_view source) {
  const std::string safe = toml_safe_text(text, source);
  try {
    return toml::parse(safe, source);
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
    parsed = toml::parse(toml_safe_text("v = " + value, "override"));
    is_value = parsed.size() == 1 && parsed.contains("v");
  } catch (const toml::parse_error &) {
  } catch (const InputError &) {
  }

  toml::node *existing = root.get(section);
  if (existing == nullptr)
    existing = &root.insert(section, toml::table{}).first->second;
  toml::table *table = existing->as_table();
  if (table == nullptr)
    throw InputError(fmt::format("'{}' must be a table (a [{}] section)", section, section));
  if (is_value)
    table->insert_or_assign(key, std::move(*parsed.get("v")));
  else if (!valid_utf8(value)) // TOML text is UTF-8: config.resolved.toml could not hold it
    throw InputError(fmt::format("malformed override '{}': the value is not valid UTF-8", ov));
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

void resolve_dt(const SectionReader &time, const Material &m, TimeConfig &t) {
  if (time.has("dt_over_rayleigh")) {
    require(!time.has("dt"), "give one of 'time.dt' and 'time.dt_over_rayleigh', not both");
    require(m.law == ContactLaw::hertz_mindlin,
            "'time.dt_over_rayleigh' applies to material.contact_law = \"hertz_mindlin\" (the "
            "linear law's step follows material.contact_time: give time.dt)");
    t.dt = t.dt_over_rayleigh * rayleigh_time(m);
  }
  t.dt_over_rayleigh = t.dt / rayleigh_time(m);  // what the resolved config says beside dt
}

void validate_dt(const Material &m, double dt) {
  if (m.law == ContactLaw::linear) {
    // A linear contact is a harmonic oscillator of period 2 t_c: 20 steps a contact at least.
    require(m.contact_time > 0, "'material.contact_time' must be > 0 with material.contact_law "
                                "= \"linear\" (the duration of a normal impact, in s)");
    require(dt <= m.contact_time / 20,
            fmt::format("'time.dt' = {} s is too long for 'material.contact_time' = {} s: at most "
                        "contact_time / 20 = {:.4g} s",
                        dt, m.contact_time, m.contact_time / 20));
    return;
  }
  require(m.contact_time == 0, "'material.contact_time' applies to material.contact_law = "
                               "\"linear\" only");
  // A stable explicit DEM step resolves the Rayleigh wave crossing a grain; 0.2 T_R is the
  // customary safe fraction (Li et al. 2005).
  const double t_rayleigh = rayleigh_time(m);
  require(dt <= 0.2 * t_rayleigh,
          fmt::format("'time.dt' = {} s exceeds 0.2 of the Rayleigh time: 0.2 * {:.4g} s = "
                      "{:.4g} s for this material",
                      dt, t_rayleigh, 0.2 * t_rayleigh));
}

} // namespace granlift::detail
