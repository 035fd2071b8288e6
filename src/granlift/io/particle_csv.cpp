#include "granlift/io/particle_csv.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "granlift/core/material.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/suggest.hpp"
#include "granlift/neighbor/cell_list.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;

namespace col {
enum : int { id, x, y, z, vx, vy, vz, wx, wy, wz, diameter, density, count };
}
constexpr int n_columns = col::count;

constexpr std::array<std::string_view, n_columns> column_names = {
    "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "diameter", "density"};

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// Reads a file one line at a time (without the newline or a trailing CR) through a 1 MB
// buffer: a state file of 200k grains is ~40 MB, and reading it whole into memory first made
// loading it twice as slow, mostly in page faults. Also reads text already in memory.
class LineReader {
public:
  explicit LineReader(const fs::path &file) : name_(file.string()), from_file_(true) {
    std::error_code ec;
    const fs::file_status st = fs::status(file, ec);
    if (!fs::exists(st)) throw InputError(fmt::format("particle file '{}' not found", name_));
    if (fs::is_directory(st))
      throw InputError(fmt::format("particle file '{}' is a directory", name_));
    in_.open(file, std::ios::binary);
    if (!in_) throw InputError(fmt::format("cannot open particle file '{}'", name_));
  }
  LineReader(std::string_view text, std::string name)
      : name_(std::move(name)), from_file_(false), text_(text), eof_(true) {}

  // The view stays valid until the next call.
  bool next(std::string_view &line) {
    while (true) {
      const std::string_view buf = from_file_ ? std::string_view(buf_) : text_;
      const auto newline = buf.find('\n', pos_);
      if (newline != std::string::npos || (eof_ && pos_ < buf.size())) {
        const std::size_t end = newline == std::string::npos ? buf.size() : newline;
        line = buf.substr(pos_, end - pos_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos_ = newline == std::string::npos ? end : end + 1;
        ++number_;
        return true;
      }
      if (eof_) return false;
      refill();
    }
  }
  std::size_t number() const { return number_; }
  const std::string &name() const { return name_; }

private:
  void refill() {
    constexpr std::size_t chunk = 1 << 20;
    buf_.erase(0, pos_);
    pos_ = 0;
    const std::size_t kept = buf_.size();
    buf_.resize(kept + chunk);
    in_.read(buf_.data() + kept, chunk);
    buf_.resize(kept + static_cast<std::size_t>(in_.gcount()));
    if (in_.bad()) throw InputError(fmt::format("cannot read particle file '{}'", name_));
    eof_ = in_.eof();
  }

  std::string name_;
  bool from_file_;
  std::ifstream in_;
  std::string buf_;
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
  bool eof_ = false;
};

bool is_blank(std::string_view line) { return trim(line).empty(); }

// Maps each field position of the header to its column.
std::vector<int> parse_header(std::string_view header, const std::string &where) {
  std::vector<int> field_column;
  std::array<bool, n_columns> seen{};
  std::size_t start = 0;
  while (true) {
    const auto comma = header.find(',', start);
    const std::string_view name =
        trim(header.substr(start, comma == std::string_view::npos ? header.npos : comma - start));
    const auto it = std::find(column_names.begin(), column_names.end(), name);
    if (it == column_names.end()) {
      const std::string_view near = detail::nearest_name(name, column_names);
      throw InputError(fmt::format(
          "{}: unknown column '{}'{}", where, name,
          near.empty() ? fmt::format(" (expected the columns {})", fmt::join(column_names, ","))
                       : fmt::format(" (did you mean '{}'?)", near)));
    }
    const int c = static_cast<int>(it - column_names.begin());
    if (seen[c]) throw InputError(fmt::format("{}: column '{}' appears twice", where, name));
    seen[c] = true;
    field_column.push_back(c);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  std::vector<std::string_view> missing;
  for (int c = 0; c < n_columns; ++c)
    if (!seen[c]) missing.push_back(column_names[c]);
  if (!missing.empty())
    throw InputError(fmt::format("{}: missing column{} '{}'", where, missing.size() > 1 ? "s" : "",
                                 fmt::join(missing, "', '")));
  return field_column;
}

// Where a row came from, formatted only when there is an error to report.
struct RowPlace {
  const std::string &file;
  std::size_t line;
};

std::int64_t parse_id(std::string_view field, const RowPlace &at) {
  std::int64_t v = 0;
  const char *last = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), last, v);
  if (ec == std::errc::result_out_of_range)
    throw InputError(
        fmt::format("{}:{}: column 'id': integer '{}' out of range", at.file, at.line, field));
  if (ec != std::errc() || ptr != last)
    throw InputError(
        fmt::format("{}:{}: column 'id': expected an integer, got '{}'", at.file, at.line, field));
  // The engine keys contact histories by 32-bit id pairs (neighbor/pair_list).
  if (v < 0 || v > std::int64_t(0xffffffff))
    throw InputError(
        fmt::format("{}:{}: column 'id': {} lies outside [0, 2^32)", at.file, at.line, field));
  return v;
}

double parse_double(std::string_view field, int c, const RowPlace &at) {
  std::string_view digits = field;
  // from_chars rejects a leading '+', which other writers emit for exponents and signs alike.
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-') digits.remove_prefix(1);
  double v = 0;
  const char *last = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), last, v);
  if (ec == std::errc::result_out_of_range)
    throw InputError(fmt::format("{}:{}: column '{}': number '{}' out of range", at.file, at.line,
                                 column_names[c], field));
  if (ec != std::errc() || ptr != last)
    throw InputError(fmt::format("{}:{}: column '{}': expected a number, got '{}'", at.file,
                                 at.line, column_names[c], field));
  if (!std::isfinite(v))
    throw InputError(fmt::format("{}:{}: column '{}': non-finite value '{}'", at.file, at.line,
                                 column_names[c], field));
  return v;
}

// The header's columns in file order (skipping blank lines and a UTF-8 byte-order mark).
std::vector<int> read_header(LineReader &lines) {
  const std::string &name = lines.name();
  std::string_view line;
  bool have_header = false;
  while (lines.next(line))
    if (!is_blank(line)) {
      have_header = true;
      break;
    }
  if (!have_header)
    throw InputError(fmt::format("{}: empty file, expected the header '{}'", name,
                                 fmt::join(column_names, ",")));
  if (lines.number() == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);
  return parse_header(line, fmt::format("{}:{}", name, lines.number()));
}

// The fields of one row, by column (the file may order them differently).
std::array<std::string_view, n_columns> split_row(std::string_view line,
                                                  const std::vector<int> &field_column,
                                                  const RowPlace &at) {
  std::array<std::string_view, n_columns> fields;
  std::size_t n_fields = 0;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    if (n_fields < field_column.size())
      fields[field_column[n_fields]] = trim(line.substr(start, end - start));
    ++n_fields;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (n_fields != field_column.size())
    throw InputError(fmt::format("{}:{}: expected {} fields, got {}", at.file, at.line,
                                 field_column.size(), n_fields));
  for (int c = 0; c < n_columns; ++c)
    if (fields[c].empty())
      throw InputError(
          fmt::format("{}:{}: column '{}': empty field", at.file, at.line, column_names[c]));
  return fields;
}

// One grain from its fields, checked: positive diameter and density, a mass and moment of
// inertia the integrator can divide by.
void add_row(Particles &p, const std::array<std::string_view, n_columns> &fields,
             const RowPlace &at) {
  const std::int64_t pid = parse_id(fields[col::id], at);
  std::array<double, n_columns> v{};
  for (int c = col::x; c < n_columns; ++c) v[c] = parse_double(fields[c], c, at);
  for (const int c : {col::diameter, col::density})
    if (v[c] <= 0)
      throw InputError(fmt::format("{}:{}: column '{}' must be > 0, got {}", at.file, at.line,
                                   column_names[c], fields[c]));
  // 1/m and 1/I must be finite and non-zero for the integrator (d^3 under- or overflows).
  const double mass = sphere_mass(v[col::diameter], v[col::density]);
  const double inertia = 0.1 * mass * v[col::diameter] * v[col::diameter];
  if (!(std::isfinite(1.0 / mass) && std::isfinite(1.0 / inertia) && std::isfinite(inertia) &&
        inertia > 0))
    throw InputError(fmt::format("{}:{}: diameter {} and density {} give a grain mass of {} kg "
                                 "and moment of inertia {} kg m^2, outside the range of a "
                                 "double",
                                 at.file, at.line, fields[col::diameter], fields[col::density],
                                 mass, inertia));
  const double pos[3] = {v[col::x], v[col::y], v[col::z]};
  const double vel[3] = {v[col::vx], v[col::vy], v[col::vz]};
  const double omega[3] = {v[col::wx], v[col::wy], v[col::wz]};
  p.push_back(pid, pos, vel, omega, v[col::diameter], v[col::density]);
}

// Each id once: the error names both lines of the first id given twice.
void check_unique_ids(std::vector<std::pair<std::int64_t, std::size_t>> id_lines,
                      const std::string &name) {
  std::sort(id_lines.begin(), id_lines.end());
  const auto dup =
      std::adjacent_find(id_lines.begin(), id_lines.end(),
                         [](const auto &a, const auto &b) { return a.first == b.first; });
  if (dup != id_lines.end())
    throw InputError(fmt::format("{}:{}: duplicate id {} (first on line {})", name,
                                 std::next(dup)->second, dup->first, dup->second));
}

Particles parse_rows(LineReader &lines) {
  const std::vector<int> field_column = read_header(lines);
  Particles p;
  std::vector<std::pair<std::int64_t, std::size_t>> id_lines;
  std::string_view line;
  while (lines.next(line)) {
    if (is_blank(line)) continue;
    const RowPlace at{lines.name(), lines.number()};
    add_row(p, split_row(line, field_column, at), at);
    id_lines.emplace_back(p.id.back(), lines.number());
  }
  check_unique_ids(std::move(id_lines), lines.name());
  return p;
}

// Cells of a coarse grid at least as wide as the largest diameter, so that touching grains lie
// in the same or adjacent cells; coarser when a fine grid would hold far more cells than grains
// (tiny grains in a large box). Along x, y the grid is periodic.
CellGrid overlap_grid(const Box &box, double range, std::size_t particles) {
  const double max_cells = std::max(27.0, 2.0 * double(particles));
  std::array<double, 3> k{};
  for (int a = 0; a < 3; ++a) {
    const double cells = std::floor(box.length(a) / range);
    k[a] = std::isfinite(cells) ? std::clamp(cells, 1.0, 1e6) : 1.0;
  }
  while (k[0] * k[1] * k[2] > max_cells) {
    const int a = int(std::max_element(k.begin(), k.end()) - k.begin());
    k[a] = std::max(1.0, std::floor(k[a] / 2));
  }
  const double length[3] = {box.length(0), box.length(1), box.length(2)};
  const int n[3] = {int(k[0]), int(k[1]), int(k[2])};
  return CellGrid::of_counts(box.lo, length, n);
}

} // namespace

Particles read_particle_csv(const std::filesystem::path &file) {
  LineReader lines(file);
  return parse_rows(lines);
}

Particles parse_particle_csv(std::string_view text, const std::string &source) {
  LineReader lines(text, source);
  return parse_rows(lines);
}

void check_particles_in_box(const Particles &p, const Box &box) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]))
      throw InputError(fmt::format("particle id {}: non-finite position ({}, {}, {})", p.id[i],
                                   p.x[i], p.y[i], p.z[i]));
    if (p.z[i] < box.lo[2] || p.z[i] > box.hi[2])
      throw InputError(fmt::format("particle id {}: z = {} lies outside the box [{}, {}] along z",
                                   p.id[i], p.z[i], box.lo[2], box.hi[2]));
  }
  check_particle_overlaps(p, box);
}

void check_particle_overlaps(const Particles &p, const Box &box, double max_fraction) {
  const std::size_t n = p.size();
  if (n == 0)
    return;
  double r_max = 0;
  for (const double r : p.radius)
    r_max = std::max(r_max, r);
  for (int a = 0; a < 3; ++a)
    if (!(box.length(a) > 0) || !std::isfinite(box.length(a)))
      return; // not a box to check
  if (!(r_max > 0) || !std::isfinite(r_max))
    return;

  // A grain wider than the period along x or y touches its own image.
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a) {
      const double overlap = 2 * p.radius[i] - box.length(a);
      if (overlap > max_fraction * 2 * p.radius[i])
        throw InputError(fmt::format(
            "particle id {} (diameter {:.6g} m) overlaps its own periodic image: the box is "
            "{:.6g} m along {}",
            p.id[i], 2 * p.radius[i], box.length(a), a == 0 ? 'x' : 'y'));
    }

  const CellGrid grid = overlap_grid(box, 2 * r_max, n);
  std::vector<double> wx(n), wy(n);
  for (std::size_t i = 0; i < n; ++i)
    wx[i] = box.wrap(0, p.x[i]), wy[i] = box.wrap(1, p.y[i]);
  CellList cells;
  cells.build(grid, wx.data(), wy.data(), p.z.data(), n);

  std::uint32_t around[27];
  for (std::size_t i = 0; i < n; ++i) {
    int own[3];
    grid.coords(cells.cell[i], own);
    const int count = grid.neighbourhood(own, around);
    for (int c = 0; c < count; ++c)
      for (std::uint32_t k = cells.start[around[c]]; k < cells.start[around[c] + 1]; ++k) {
        const std::size_t j = cells.order[k];
        if (j <= i)
          continue;
        const double ex = box.min_image(0, p.x[i] - p.x[j]);
        const double ey = box.min_image(1, p.y[i] - p.y[j]);
        const double ez = p.z[i] - p.z[j];
        const double dist = std::sqrt(ex * ex + ey * ey + ez * ez);
        const double smaller = 2 * std::min(p.radius[i], p.radius[j]);
        const double overlap = p.radius[i] + p.radius[j] - dist;
        if (overlap > max_fraction * smaller)
          throw InputError(fmt::format(
              "particles id {} and id {} overlap by {:.3g} of the smaller diameter (centres "
              "{:.6g} m apart, diameters {:.6g} m and {:.6g} m); at most {:g} is accepted",
              p.id[i], p.id[j], overlap / smaller, dist, 2 * p.radius[i], 2 * p.radius[j],
              max_fraction));
      }
  }
}

std::string particle_csv_text(const Particles &p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "{}\n", fmt::join(column_names, ","));
  for (const std::size_t i : order)
    fmt::format_to(std::back_inserter(buf),
                   "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
                   "{:.17g},{:.17g}\n",
                   p.id[i], p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i],
                   p.wz[i], 2.0 * p.radius[i], p.density[i]);
  return std::string(buf.data(), buf.size());
}

void write_particle_csv(const std::filesystem::path &file, const Particles &p) {
  write_file_atomic(file, particle_csv_text(p));
}

} // namespace granlift
