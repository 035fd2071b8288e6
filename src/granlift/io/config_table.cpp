#include "granlift/io/config_table.hpp"

namespace granlift::detail {

namespace fs = std::filesystem;

std::string Bounds::rule() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return fmt::format("lie in {}{}, {}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
  if (has_lo)
    return fmt::format("be {} {}", lo_open ? ">" : ">=", lo);
  if (has_hi)
    return fmt::format("be {} {}", hi_open ? "<" : "<=", hi);
  return "be a number";
}

void check_bounds(const SectionReader &r, std::string_view key, const Bounds &b, double v,
                  std::string_view element) {
  if (!b.holds(v))
    throw InputError(fmt::format("'{}'{} must {}{}{}, got {}", r.key(key), element, b.rule(),
                                 b.note.empty() ? "" : " ", b.note, v));
}

fs::path read_path(const ReadContext &c, std::string_view key, Need need) {
  const std::string file = c.reader.string(key);
  if (file.empty()) {
    require(need != Need::required, fmt::format("'{}' must not be empty", c.reader.key(key)));
    return {};
  }
  return fs::absolute(c.base_dir / fs::path(file)).lexically_normal();
}

const std::vector<Field<Material>> &material_fields() {
  static const std::vector<Field<Material>> f = {
      field(&Material::diameter, "diameter", {.unit = "m", .doc = "grain diameter d", .bounds = positive()}),
      field(&Material::density, "density",
            {.unit = "kg/m^3", .doc = "grain density rho_g", .bounds = positive()}),
      field(&Material::young, "young", {.unit = "Pa", .doc = "Young's modulus E", .bounds = positive()}),
      field(&Material::poisson, "poisson",
            {.doc = "Poisson's ratio nu", .bounds = in_range(-1, 0.5, "()")}),
      field(&Material::restitution, "restitution",
            {.doc = "normal restitution coefficient e", .bounds = in_range(0, 1, "(]")}),
      field(&Material::friction, "friction",
            {.doc = "grain friction coefficient mu_g", .bounds = at_least(0)}),
      field(&Material::law, "contact_law",
            {.doc = "\"hertz_mindlin\" (young, poisson) or \"linear\" (contact_time)"}),
      field(&Material::contact_time, "contact_time",
            {.unit = "s", .doc = "linear law: duration of a normal impact (any speed)",
             .bounds = at_least(0), .default_doc = "none"}),
      field(&Material::rolling_friction, "rolling_friction",
            {.doc = "rolling friction coefficient mu_r: a rolling torque up to mu_r R* |Fn| "
                    "(0: none, the paper's model)",
             .bounds = in_range(0, 1, "[]")}),
      field(&Material::rolling_damping, "rolling_damping",
            {.doc = "rolling dashpot as a fraction of the rolling mode's critical damping",
             .bounds = in_range(0, 1, "[]")}),
  };
  return f;
}

Field<TimeConfig> dt_field() {
  return field(&TimeConfig::dt, "dt",
               {.unit = "s", .doc = "time step (at most 0.2 of the Rayleigh time; or dt_over_rayleigh)",
                .bounds = positive()});
}

Field<TimeConfig> dt_over_rayleigh_field() {
  return field(&TimeConfig::dt_over_rayleigh, "dt_over_rayleigh",
               {.doc = "the time step as this fraction of the Rayleigh time, which follows "
                       "material.young, density, diameter and poisson (instead of dt)",
                .bounds = in_range(0, 0.2, "(]"), .need = Need::derived, .default_doc = "none"});
}

const std::vector<Field<NeighborConfig>> &neighbor_fields() {
  static const std::vector<Field<NeighborConfig>> f = {
      field(&NeighborConfig::skin, "skin",
            {.unit = "m", .doc = "Verlet skin (0: 0.1 d)", .bounds = at_least(0), .default_doc = "0.1 d"}),
  };
  return f;
}

const std::vector<Field<CheckpointSection>> &checkpoint_fields() {
  static const std::vector<Field<CheckpointSection>> f = {
      field(&CheckpointSection::every, "every",
            {.doc = "steps between checkpoints (0: only on SIGINT/SIGTERM)",
             .bounds = at_least(0, "(0: no periodic checkpoints)")}),
      field(&CheckpointSection::keep, "keep",
            {.doc = "keep checkpoint.h5 after the run has finished"}),
  };
  return f;
}

const std::vector<Field<ChecksSection>> &checks_fields() {
  static const std::vector<Field<ChecksSection>> f = {
      field(&ChecksSection::every, "every",
            {.doc = "steps between blow-up checks", .bounds = positive()}),
      field(&ChecksSection::max_overlap_d, "max_overlap_d",
            {.unit = "smaller d",
             .doc = "overlap past which the run stops (grains passing through each other)",
             .bounds = in_range(0, 1, "()")}),
      field(&ChecksSection::warn_overlap_d, "warn_overlap_d",
            {.unit = "smaller d", .doc = "overlap past which the log warns, once",
             .bounds = in_range(0, 1, "()")}),
  };
  return f;
}

} // namespace granlift::detail

namespace granlift {

std::string keys_markdown(const std::vector<ConfigKey> &keys) {
  std::string out = "| key | meaning | unit | default |\n|---|---|---|---|\n";
  for (const ConfigKey &k : keys)
    out += fmt::format("| `{}.{}` | {} | {} | {} |\n", k.section, k.key, k.doc, k.unit, k.default_);
  return out;
}

} // namespace granlift
