#include "granlift/io/study_config.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "granlift/io/errors.hpp"
#include "granlift/io/config_table.hpp"
#include "granlift/io/toml_util.hpp"

namespace granlift::detail {
template <> struct EnumNames<SizeLaw> {
  static constexpr std::array<std::pair<SizeLaw, std::string_view>, 2> names{{
      {SizeLaw::uniform, "uniform"},
      {SizeLaw::truncated_normal, "truncated_normal"},
  }};
};
template <> struct EnumNames<StudyMode> {
  static constexpr std::array<std::pair<StudyMode, std::string_view>, 3> names{{
      {StudyMode::free_surface, "free_surface"},
      {StudyMode::lid, "lid"},
      {StudyMode::lid_no_gravity, "lid_no_gravity"},
  }};
};
} // namespace granlift::detail

namespace granlift {

namespace {

namespace fs = std::filesystem;
using namespace detail;

const std::vector<Field<StudySection>> &study_fields() {
  using S = StudySection;
  static const std::vector<Field<S>> f = {
      field(&S::mode, "mode", {.doc = "\"free_surface\", \"lid\" or \"lid_no_gravity\"",
                               .need = Need::required}),
      field(&S::D_over_d, "D_over_d",
            {.doc = "cylinder diameter D/d (or cylinder_diameter; one of them)",
             .bounds = positive(), .default_doc = "required"}),
      field(&S::cylinder_diameter, "cylinder_diameter",
            {.unit = "m", .doc = "cylinder diameter D (or D_over_d)", .bounds = positive(),
             .need = Need::derived, .default_doc = "none"}),
      field(&S::box_d, "box_d",
            {.unit = "d", .doc = "[Lx, Ly, Lz]; x, y periodic; Lz holds the bed, the lid and 3 d",
             .bounds = positive(), .need = Need::required}),
      field(&S::depth_over_D, "depth_over_D",
            {.doc = "target h/D: free surface above the axis", .bounds = at_least(0.5, "(the surface above the top of the cylinder)"), .need = Need::required}),
      field(&S::axis_height_over_D, "axis_height_over_D",
            {.doc = "axis height above the box floor z = 0, in D",
             .default_doc = "max(depth_over_D, 4)"}),
      field(&S::lid_density_ratio, "lid_density_ratio",
            {.doc = "rho*_g / rho_g of the lid (lid modes; paper 60-210)", .bounds = at_least(1)}),
      field(&S::U0, "U0", {.unit = "m/s", .doc = "drive speed of the bottom (and lid)", .bounds = positive("m/s")}),
      field(&S::displacement_D, "displacement_D",
            {.unit = "D", .doc = "drive length N_D (a warning when N_D D > Lx)", .bounds = positive()}),
      field(&S::steady_after_D, "steady_after_D",
            {.unit = "D", .doc = "start of the steady window (< displacement_D)"}),
      field(&S::seed, "seed", {.doc = "random seed (bottom jitter, pouring)"}),
      field(&S::size_distribution, "size_distribution",
            {.doc = "bulk diameters: \"uniform\" (polydispersity) or \"truncated_normal\" "
                    "(size_std, size_cut)"}),
      field(&S::polydispersity, "polydispersity",
            {.doc = "uniform: bulk diameters in d [1 - p, 1 + p]", .bounds = in_range(0, 0.5, "[)")}),
      field(&S::size_std, "size_std",
            {.doc = "truncated_normal: standard deviation of d_i / d before the cut (the "
                    "experiment's 530 +- 30 um beads: 0.0566)",
             .bounds = in_range(0, 0.25, "[]")}),
      field(&S::size_cut, "size_cut",
            {.doc = "truncated_normal: diameters within d (1 +- size_cut size_std)",
             .bounds = in_range(0.5, 5, "[]")}),
      field(&S::packing_file, "packing_file",
            {.doc = "reuse a saved packing.csv (with its packing.json) instead of pouring",
             .default_doc = "none"}),
      field(&S::sample_every, "sample_every",
            {.doc = "steps between rows of forces.csv", .bounds = positive()}),
      field(&S::settle_energy, "settle_energy",
            {.unit = "m g d", .doc = "settled: kinetic energy per mobile grain below this",
             .bounds = positive()}),
      field(&S::settle_damping, "settle_damping",
            {.doc = "fraction of grain velocity removed per check while settling (0: off)",
             .bounds = in_range(0, 1, "[)")}),
      field(&S::settle_check_every, "settle_check_every",
            {.doc = "steps between settling checks", .bounds = positive()}),
      field(&S::settle_window, "settle_window",
            {.doc = "consecutive checks below settle_energy", .bounds = positive()}),
      field(&S::settle_max_steps, "settle_max_steps",
            {.doc = "most settling steps (then a warning, and the run goes on)", .bounds = positive()}),
      field(&S::pour_slab_d, "pour_slab_d",
            {.unit = "d", .doc = "height of the pouring slab above the bed",
             .bounds = at_least(2, "(grain diameters)")}),
      field(&S::pour_fill, "pour_fill",
            {.doc = "solid fraction of each pouring pass",
             .bounds = in_range(0, 0.35, "(]", "(random insertion jams near 0.38)")}),
      field(&S::pour_friction, "pour_friction",
            {.doc = "grain friction while pouring, restored before the lid and settling "
                    "(lower: a denser bed)",
             .bounds = at_least(0), .default_doc = "material.friction"}),
      field(&S::pour_rolling_friction, "pour_rolling_friction",
            {.doc = "grain rolling friction mu_r while pouring, restored with the friction "
                    "(0: a bed poured as without rolling resistance)",
             .bounds = in_range(0, 1, "[]"), .default_doc = "material.rolling_friction"}),
      field(&S::pour_energy, "pour_energy",
            {.unit = "m g d", .doc = "a pass has landed: kinetic energy per grain below this",
             .bounds = positive()}),
      field(&S::bottom_jitter_d, "bottom_jitter_d",
            {.unit = "d", .doc = "bottom spheres' random z offsets, uniform in [0, j]",
             .bounds = in_range(0, 0.5, "[]")}),
  };
  return f;
}

const std::vector<Field<TimeConfig>> &time_fields() {
  static const std::vector<Field<TimeConfig>> f = {dt_field(), dt_over_rayleigh_field()};
  return f;
}

const std::vector<Field<FieldsSection>> &fields_fields() {
  using F = FieldsSection;
  static const std::vector<Field<F>> f = {
      field(&F::enabled, "enabled", {.doc = "measure the coarse-grained fields"}),
      field(&F::grid, "grid",
            {.doc = "[nx, ny, nz] points of the field grid", .bounds = in_range(1, 4096, "[]")}),
      field(&F::window_d, "window_d",
            {.unit = "d", .doc = "coarse-graining window radius R", .bounds = positive()}),
      field(&F::every, "every",
            {.doc = "steps between field samples (steady window)", .bounds = positive()}),
  };
  return f;
}

const std::vector<Field<StudyOutputSection>> &output_fields() {
  using O = StudyOutputSection;
  static const std::vector<Field<O>> f = {
      series_every_field<O>(),
      field(&O::plots, "plots", {.doc = "draw the figures (analysis/plot_run.py) at the end"}),
      field(&O::angular_stress, "angular_stress",
            {.doc = "write stress_angular.csv (64 sectors of the cylinder)"}),
      field(&O::angular_every, "angular_every",
            {.doc = "steps between angular-stress samples (steady window)", .bounds = positive()}),
      field(&O::snapshot_every, "snapshot_every",
            {.doc = "drive steps between particle snapshots for ParaView (0: none)",
             .bounds = at_least(0, "(0: no snapshots)")}),
  };
  return f;
}

// The sections of a study config, in the order config.resolved.toml writes them.
const Sections<StudyConfig> &sections() {
  static const Sections<StudyConfig> s = {
      section("study", &StudyConfig::study, study_fields()),
      section("material", &StudyConfig::material, material_fields()),
      section("time", &StudyConfig::time, time_fields()),
      section("neighbor", &StudyConfig::neighbor, neighbor_fields()),
      section("fields", &StudyConfig::fields, fields_fields()),
      section("output", &StudyConfig::output, output_fields()),
      section("checkpoint", &StudyConfig::checkpoint, checkpoint_fields()),
      section("checks", &StudyConfig::checks, checks_fields()),
  };
  return s;
}

const ConfigSchema &schema() {
  static const ConfigSchema s = schema_of(sections());
  return s;
}

// Heaviest lid (physics.md §3 step 5): one lid sphere's weight, ρ*g/ρg · m g, pressed on a single
// grain-grain Hertz contact (k*n of Table I; the lid spheres have the grains' d and moduli)
// compresses it by δ = (ρ*g/ρg · m g / k*n)^(2/3); δ must stay below kMaxLidOverlap · d.
// Hertz theory and the Table I coefficients are small-strain results, and deeper in the bed
// the contact forces carry the lid's whole load: in a settled reduced fig8_lid bed (ρ*g/ρg =
// 100, δ = 0.009 d) the largest overlap was 0.035 d, about 4 times δ. At the bound (δ = 0.02 d,
// ρ*g/ρg ≈ 307 for the default material, 1.5 times the paper's heaviest lid of 210) the peak stays
// near 0.07 d, far below the 0.5 d at which a saved packing would be refused on reading
// (kMaxInputOverlap), so every packing the study writes can be reused. The time step is not the
// limit: the lid's own Rayleigh time is √(ρ*g/ρg) times the grains', and the stiffness of the
// loaded contact only grows as F^(1/3) (at the bound, with dt = 0.2 T_R, a bulk grain under a
// lid sphere still takes some 13 steps per half period of its contact oscillation, 26 at the
// default dt = 1e-5 s).
constexpr double kMaxLidOverlap = 0.02;
// Larger boxes than this are typos, not studies: 1e8 d^3 holds about 6e7 grains, 600 times the
// paper's 140 x 10 x 120 d (and more memory than a 2-core machine has).
constexpr double kMaxBoxVolume_d3 = 1e8;
// 1e7 field points (the paper's grid has 43,200) need some 2 GB of accumulators.
constexpr double kMaxFieldPoints = 1e7;
// A drive of more steps cannot finish (at 1e7 particle-steps/s, a 1e4-grain bed runs 1e3
// steps/s, so 1e12 steps take 30 years); the bound also keeps the step count an exact integer.
constexpr double kMaxDriveSteps = 1e12;

// The box holds the bed, the cylinder, the lid and room to pour (checks between keys; each
// key's own bounds are in its table).
void validate_box(StudyConfig &c) {
  const StudySection &s = c.study;
  const double d = c.material.diameter;
  const double volume = s.box_d[0] * s.box_d[1] * s.box_d[2];
  require(volume <= kMaxBoxVolume_d3,
          fmt::format("'study.box_d' = [{}, {}, {}] holds {:.3g} d^3: at most {:g} d^3 (about 6e7 "
                      "grains)",
                      s.box_d[0], s.box_d[1], s.box_d[2], volume, kMaxBoxVolume_d3));
  // The cell list needs 3 cells of 2 r_max + skin across x and y.
  const double skin_d = (c.neighbor.skin > 0 ? c.neighbor.skin : 0.1 * d) / d;
  const double min_width = 3.0 * (s.bulk_sizes().largest() + skin_d) + 0.5;
  for (const auto &[axis, name] : {std::pair{1, "Ly"}, std::pair{0, "Lx"}})
    require(s.box_d[axis] >= min_width,
            fmt::format("'study.box_d' {} = {} d is too narrow: at least {:.3g} d (three "
                        "neighbour cells)",
                        name, s.box_d[axis], min_width));
  require(s.box_d[0] >= s.D_over_d + 4,
          fmt::format("'study.box_d' Lx = {} d must exceed the cylinder diameter by 4 d "
                      "(D = {:.4g} d)",
                      s.box_d[0], s.D_over_d));
  // Axis high enough that the cylinder clears the bottom layer by 2 d.
  const double min_axis = 0.5 + (1.0 + 2.0) / s.D_over_d;
  require(s.axis_height_over_D >= min_axis,
          fmt::format("'study.axis_height_over_D' = {} puts the cylinder within 2 d of the "
                      "bottom layer: at least {:.4g}",
                      s.axis_height_over_D, min_axis));
  const double top_d = (s.axis_height_over_D + 0.5) * s.D_over_d;
  require(top_d <= s.box_d[2],
          fmt::format("'study.axis_height_over_D' = {} puts the top of the cylinder at {:.4g} d, "
                      "above the box (Lz = {} d)",
                      s.axis_height_over_D, top_d, s.box_d[2]));
  const double surface_d = (s.axis_height_over_D + s.depth_over_D) * s.D_over_d;
  const double need_d = surface_d + (has_lid(s.mode) ? 1.0 : 0.0) + 3.0;
  require(s.box_d[2] >= need_d,
          fmt::format("'study.box_d' Lz = {} d leaves no room to pour: the surface ends at "
                      "{:.4g} d (axis_height_over_D + depth_over_D = {:.4g} D), so Lz must be "
                      "at least {:.4g} d",
                      s.box_d[2], surface_d, s.axis_height_over_D + s.depth_over_D, need_d));
  if (s.box_d[2] < surface_d + 10)
    c.warnings.push_back(fmt::format(
        "study.box_d: Lz = {} d leaves only {:.3g} d above the final surface for pouring; "
        "pouring will take many passes",
        s.box_d[2], s.box_d[2] - surface_d));
}

void validate_lid(const StudyConfig &c) {
  const StudySection &s = c.study;
  if (!has_lid(s.mode))
    return;
  const TableI t = table_one(c.material);
  const double weight = s.lid_density_ratio * t.grain_mass * kGravity;
  const double overlap_d = static_overlap(c.material, t.grain_grain, weight) / c.material.diameter;
  const double max_ratio = s.lid_density_ratio * kMaxLidOverlap / overlap_d *
                           (c.material.law == ContactLaw::linear ? 1.0 : std::sqrt(kMaxLidOverlap / overlap_d));
  require(overlap_d <= kMaxLidOverlap,
          fmt::format("'study.lid_density_ratio' = {} is too heavy for this material: one lid "
                      "sphere's weight compresses a Hertz contact by {:.3g} d, at most {:g} d "
                      "is accepted, i.e. lid_density_ratio <= {:.4g}",
                      s.lid_density_ratio, overlap_d, kMaxLidOverlap, max_ratio));
}

void validate_drive(StudyConfig &c) {
  const StudySection &s = c.study;
  const double D = s.cylinder_diameter;
  const double drive_steps = s.displacement_D * D / (s.U0 * c.time.dt);
  require(drive_steps <= kMaxDriveSteps,
          fmt::format("'study.U0' = {} m/s makes the drive of displacement_D = {} D last {:.3g} "
                      "steps of {} s: at most {:g}",
                      s.U0, s.displacement_D, drive_steps, c.time.dt, kMaxDriveSteps));
  require(s.steady_after_D >= 0 && s.steady_after_D < s.displacement_D,
          fmt::format("'study.steady_after_D' must lie in [0, displacement_D = {}), got {}",
                      s.displacement_D, s.steady_after_D));
  // physics.md §3 step 9: beyond Lx the cylinder ploughs through its own wake.
  const double Lx = s.box_d[0] * c.material.diameter;
  if (s.displacement_D * D > Lx)
    c.warnings.push_back(fmt::format(
        "study.displacement_D: a drive of {} D = {:.4g} m is longer than the box (Lx = {:.4g} m "
        "= {:.3g} D): the cylinder meets its own wake through the periodic boundary",
        s.displacement_D, s.displacement_D * D, Lx, Lx / D));
}

// The keys of the size law that is not chosen stay unset; the chosen one's spread leaves every
// diameter positive.
void validate_sizes(const StudyConfig &c) {
  const StudySection &s = c.study;
  if (s.size_distribution == SizeLaw::uniform) {
    require(s.size_std == 0, fmt::format("'study.size_std' = {} applies to size_distribution = "
                                         "\"truncated_normal\" only (uniform sizes: polydispersity)",
                                         s.size_std));
    return;
  }
  require(s.polydispersity == 0,
          fmt::format("'study.polydispersity' = {} applies to size_distribution = \"uniform\" "
                      "only (truncated_normal: size_std, size_cut)",
                      s.polydispersity));
  require(s.size_std > 0, "'study.size_std' must be > 0 with size_distribution = "
                          "\"truncated_normal\"");
  require(s.size_std * s.size_cut < 0.5,
          fmt::format("'study.size_std' x 'study.size_cut' = {:.3g}: the smallest grains would be "
                      "below d/2 (at most 0.5)",
                      s.size_std * s.size_cut));
}

void validate(StudyConfig &c) {
  validate_dt(c.material, c.time.dt);
  validate_sizes(c);
  validate_box(c);
  validate_lid(c);
  validate_drive(c);
  const FieldsSection &f = c.fields;
  const double points = double(f.grid[0]) * double(f.grid[1]) * double(f.grid[2]);
  require(points <= kMaxFieldPoints,
          fmt::format("'fields.grid' = [{}, {}, {}] has {:.3g} points: at most {:g}", f.grid[0],
                      f.grid[1], f.grid[2], points, kMaxFieldPoints));
}

// Exactly one of D_over_d and cylinder_diameter gives D; the other follows. The axis defaults
// to the middle of the bed as in the paper's h/D = 16 runs, and at least 4 D above the bottom
// so that it stays clear of the entrained bottom layer.
void resolve_cylinder(const SectionReader &st, StudyConfig &c) {
  StudySection &s = c.study;
  const bool by_ratio = st.has("D_over_d"), by_size = st.has("cylinder_diameter");
  require(by_ratio != by_size, by_ratio ? "give one of 'study.D_over_d' and "
                                          "'study.cylinder_diameter', not both"
                                        : "missing required key 'study.D_over_d' (a number; "
                                          "or 'study.cylinder_diameter' in m)");
  if (by_ratio)
    s.cylinder_diameter = s.D_over_d * c.material.diameter;
  else
    s.D_over_d = s.cylinder_diameter / c.material.diameter;
  if (!st.has("axis_height_over_D"))
    s.axis_height_over_D = std::max(s.depth_over_D, 4.0);
}

StudyConfig convert(const toml::table &root, const fs::path &base_dir) {
  if (const auto *time = root.get_as<toml::table>("time"); time && time->contains("steps"))
    throw InputError("'time.steps' is not used by a study: the drive lasts "
                     "study.displacement_D cylinder diameters at study.U0");
  check_known_keys(root, schema());
  StudyConfig c;
  read_sections(root, base_dir, sections(), c);
  resolve_cylinder(SectionReader(root, "study"), c);
  resolve_dt(SectionReader(root, "time"), c.material, c.time);
  if (!SectionReader(root, "study").has("pour_friction"))  // the material's, written out so
    c.study.pour_friction = c.material.friction;
  if (!SectionReader(root, "study").has("pour_rolling_friction"))
    c.study.pour_rolling_friction = c.material.rolling_friction;
  validate(c);
  if (c.neighbor.skin == 0)
    c.neighbor.skin = 0.1 * c.material.diameter;
  return c;
}

toml::table parse_with_overrides(std::string_view text, std::string_view source,
                                 const std::vector<std::string> &overrides) {
  toml::table root = detail::parse_toml(text, source);
  for (const std::string &ov : overrides)
    detail::apply_override(root, ov, schema());
  return root;
}

} // namespace

std::string_view mode_name(StudyMode m) { return ValueIo<StudyMode>::enum_name(m); }

bool is_study_config(const std::filesystem::path &file, const std::vector<std::string> &overrides) {
  try {
    const std::string text = detail::read_config_text(file);
    const toml::table root = detail::parse_toml(text, file.string());
    if (root.contains("study"))
      return true;
    return std::any_of(overrides.begin(), overrides.end(),
                       [](const std::string &o) { return o.rfind("study.", 0) == 0; });
  } catch (const InputError &) {
    return false;
  }
}

StudyConfig load_study_config(const std::filesystem::path &file,
                              const std::vector<std::string> &overrides) {
  const std::string text = detail::read_config_text(file);
  StudyConfig c = convert(parse_with_overrides(text, file.string(), overrides),
                          fs::absolute(file).parent_path());
  c.source = fs::absolute(file).lexically_normal();
  return c;
}

StudyConfig parse_study_config(const std::string &toml_text, const std::filesystem::path &base_dir,
                               const std::vector<std::string> &overrides) {
  return convert(parse_with_overrides(toml_text, "<config>", overrides), base_dir);
}

StudyShape read_study_shape(const std::string &toml_text, const std::vector<std::string> &overrides) {
  const toml::table root = parse_with_overrides(toml_text, "<config>", overrides);
  StudyConfig c;
  const fs::path here;
  read_fields(root, "material", here, material_fields(), c.material);
  const SectionReader st(root, "study");
  const ReadContext ctx{st, here};
  StudyShape shape;
  shape.mode = ValueIo<StudyMode>::read(ctx, "mode", {});
  shape.D_over_d = st.has("D_over_d") ? st.number("D_over_d")
                                      : st.number("cylinder_diameter") / c.material.diameter;
  shape.depth_over_D = st.number("depth_over_D");
  return shape;
}

std::optional<StudyConfig> reread_study_config(const std::string &resolved_toml) {
  try {
    return parse_study_config(resolved_toml, "/");
  } catch (const InputError &) {
    return std::nullopt;
  }
}

std::string to_toml(const StudyConfig &c) {
  std::string s = "# Resolved study configuration: every key with the value in effect.\n";
  if (!c.source.empty())
    s += "# From " + c.source.string() + "\n";
  return s + sections_text(sections(), c);
}

std::vector<ConfigKey> study_config_keys() { return keys_of(sections()); }

} // namespace granlift
