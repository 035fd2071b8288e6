#include "granlift/io/study_config.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "granlift/io/errors.hpp"
#include "granlift/io/toml_util.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;
using detail::ConfigSchema;
using detail::kCheckpointSchema;
using detail::kChecksSchema;
using detail::read_run_control;
using detail::run_control_toml;
using detail::format_array;
using detail::format_double;
using detail::format_string;
using detail::require;
using detail::SectionReader;
using detail::validate_material_and_dt;

// The one list of valid sections and keys of a study config.
const ConfigSchema &schema() {
  static const ConfigSchema s = {
      {"study",
       {"mode",
        "D_over_d",
        "cylinder_diameter",
        "box_d",
        "depth_over_D",
        "axis_height_over_D",
        "lid_density_ratio",
        "U0",
        "displacement_D",
        "steady_after_D",
        "seed",
        "polydispersity",
        "packing_file",
        "sample_every",
        "settle_energy",
        "settle_damping",
        "settle_check_every",
        "settle_window",
        "settle_max_steps",
        "pour_slab_d",
        "pour_fill",
        "pour_energy",
        "bottom_jitter_d"}},
      {"material", {"diameter", "density", "young", "poisson", "restitution", "friction"}},
      {"time", {"dt"}},
      {"neighbor", {"skin"}},
      {"fields", {"enabled", "grid", "window_d", "every"}},
      {"output", {"series_every", "plots", "angular_stress", "angular_every", "snapshot_every"}},
      kCheckpointSchema,
      kChecksSchema,
  };
  return s;
}

// physics.md §1 gravity, which the study applies (study/protocol.hpp kGravity).
constexpr double kStudyGravity = 9.81;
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

StudyMode parse_mode(const std::string &s) {
  if (s == "free_surface")
    return StudyMode::free_surface;
  if (s == "lid")
    return StudyMode::lid;
  if (s == "lid_no_gravity")
    return StudyMode::lid_no_gravity;
  throw InputError(fmt::format(
      "'study.mode' must be \"free_surface\", \"lid\" or \"lid_no_gravity\", got \"{}\"", s));
}

std::int64_t positive_integer(const SectionReader &r, std::string_view key, std::int64_t fallback) {
  const std::int64_t v = r.integer(key, fallback);
  require(v > 0, fmt::format("'{}' must be > 0, got {}", r.key(key), v));
  return v;
}

void validate(StudyConfig &c) {
  validate_material_and_dt(c.material, c.dt);
  require(c.skin >= 0, fmt::format("'neighbor.skin' must be >= 0, got {}", c.skin));

  StudySection &s = c.study;
  const double d = c.material.diameter;
  require(s.D_over_d > 0, fmt::format("'study.D_over_d' must be > 0, got {}", s.D_over_d));
  const double D = s.cylinder_diameter;
  for (int a = 0; a < 3; ++a)
    require(s.box_d[a] > 0,
            fmt::format("'study.box_d' element {} must be > 0, got {}", a, s.box_d[a]));
  require(s.polydispersity >= 0 && s.polydispersity < 0.5,
          fmt::format("'study.polydispersity' must lie in [0, 0.5), got {}", s.polydispersity));
  const double volume = s.box_d[0] * s.box_d[1] * s.box_d[2];
  require(volume <= kMaxBoxVolume_d3,
          fmt::format("'study.box_d' = [{}, {}, {}] holds {:.3g} d^3: at most {:g} d^3 (about 6e7 "
                      "grains)",
                      s.box_d[0], s.box_d[1], s.box_d[2], volume, kMaxBoxVolume_d3));
  // The cell list needs 3 cells of 2 r_max + skin across x and y.
  const double skin_d = (c.skin > 0 ? c.skin : 0.1 * d) / d;
  const double min_width = 3.0 * ((1 + s.polydispersity) + skin_d) + 0.5;
  require(s.box_d[1] >= min_width,
          fmt::format("'study.box_d' Ly = {} d is too narrow: at least {:.3g} d (three "
                      "neighbour cells)",
                      s.box_d[1], min_width));
  require(s.box_d[0] >= min_width,
          fmt::format("'study.box_d' Lx = {} d is too narrow: at least {:.3g} d (three "
                      "neighbour cells)",
                      s.box_d[0], min_width));
  require(s.box_d[0] >= s.D_over_d + 4,
          fmt::format("'study.box_d' Lx = {} d must exceed the cylinder diameter by 4 d "
                      "(D = {:.4g} d)",
                      s.box_d[0], s.D_over_d));
  require(s.depth_over_D >= 0.5,
          fmt::format("'study.depth_over_D' must be >= 0.5 (the surface above the top of the "
                      "cylinder), got {}",
                      s.depth_over_D));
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
  require(s.lid_density_ratio >= 1,
          fmt::format("'study.lid_density_ratio' must be >= 1, got {}", s.lid_density_ratio));
  if (has_lid(s.mode)) {
    const TableI t = table_one(c.material);
    const double weight = s.lid_density_ratio * t.grain_mass * kStudyGravity;
    const double overlap_d = std::pow(weight / t.grain_grain.kn_star, 2.0 / 3.0) / d;
    const double max_ratio = t.grain_grain.kn_star * std::pow(kMaxLidOverlap * d, 1.5) /
                             (t.grain_mass * kStudyGravity);
    require(overlap_d <= kMaxLidOverlap,
            fmt::format("'study.lid_density_ratio' = {} is too heavy for this material: one lid "
                        "sphere's weight compresses a Hertz contact by {:.3g} d, at most {:g} d "
                        "is accepted, i.e. lid_density_ratio <= {:.4g}",
                        s.lid_density_ratio, overlap_d, kMaxLidOverlap, max_ratio));
  }
  require(s.U0 > 0, fmt::format("'study.U0' must be > 0 m/s, got {}", s.U0));
  require(s.displacement_D > 0,
          fmt::format("'study.displacement_D' must be > 0, got {}", s.displacement_D));
  const double drive_steps = s.displacement_D * D / (s.U0 * c.dt);
  require(drive_steps <= kMaxDriveSteps,
          fmt::format("'study.U0' = {} m/s makes the drive of displacement_D = {} D last {:.3g} "
                      "steps of {} s: at most {:g}",
                      s.U0, s.displacement_D, drive_steps, c.dt, kMaxDriveSteps));
  require(s.steady_after_D >= 0 && s.steady_after_D < s.displacement_D,
          fmt::format("'study.steady_after_D' must lie in [0, displacement_D = {}), got {}",
                      s.displacement_D, s.steady_after_D));
  // physics.md §3 step 9: beyond Lx the cylinder ploughs through its own wake.
  const double Lx = s.box_d[0] * d;
  if (s.displacement_D * D > Lx)
    c.warnings.push_back(fmt::format(
        "study.displacement_D: a drive of {} D = {:.4g} m is longer than the box (Lx = {:.4g} m "
        "= {:.3g} D): the cylinder meets its own wake through the periodic boundary",
        s.displacement_D, s.displacement_D * D, Lx, Lx / D));
  require(s.settle_energy > 0,
          fmt::format("'study.settle_energy' must be > 0, got {}", s.settle_energy));
  require(s.settle_damping >= 0 && s.settle_damping < 1,
          fmt::format("'study.settle_damping' must lie in [0, 1), got {}", s.settle_damping));
  require(s.pour_energy > 0, fmt::format("'study.pour_energy' must be > 0, got {}", s.pour_energy));
  require(s.pour_slab_d >= 2,
          fmt::format("'study.pour_slab_d' must be >= 2 (grain diameters), got {}", s.pour_slab_d));
  require(s.pour_fill > 0 && s.pour_fill <= 0.35,
          fmt::format("'study.pour_fill' must lie in (0, 0.35] (random insertion jams near "
                      "0.38), got {}",
                      s.pour_fill));
  require(s.bottom_jitter_d >= 0 && s.bottom_jitter_d <= 0.5,
          fmt::format("'study.bottom_jitter_d' must lie in [0, 0.5], got {}", s.bottom_jitter_d));

  const FieldsSection &f = c.fields;
  const double points = double(f.grid[0]) * double(f.grid[1]) * double(f.grid[2]);
  require(points <= kMaxFieldPoints,
          fmt::format("'fields.grid' = [{}, {}, {}] has {:.3g} points: at most {:g}", f.grid[0],
                      f.grid[1], f.grid[2], points, kMaxFieldPoints));
  require(f.window_d > 0, fmt::format("'fields.window_d' must be > 0, got {}", f.window_d));
}

StudyConfig convert(const toml::table &root, const fs::path &base_dir) {
  if (const auto *time = root.get_as<toml::table>("time"); time && time->contains("steps"))
    throw InputError("'time.steps' is not used by a study: the drive lasts "
                     "study.displacement_D cylinder diameters at study.U0");
  detail::check_known_keys(root, schema());
  StudyConfig c;

  c.material = detail::read_material(root);
  c.dt = SectionReader(root, "time").number("dt", c.dt);
  c.skin = SectionReader(root, "neighbor").number("skin", 0.0);

  const SectionReader st(root, "study");
  StudySection &s = c.study;
  s.mode = parse_mode(st.string("mode"));
  const bool by_ratio = st.has("D_over_d"), by_size = st.has("cylinder_diameter");
  require(by_ratio != by_size, by_ratio ? "give one of 'study.D_over_d' and "
                                          "'study.cylinder_diameter', not both"
                                        : "missing required key 'study.D_over_d' (a number; "
                                          "or 'study.cylinder_diameter' in m)");
  if (by_ratio) {
    s.D_over_d = st.number("D_over_d");
    s.cylinder_diameter = s.D_over_d * c.material.diameter;
  } else {
    s.cylinder_diameter = st.number("cylinder_diameter");
    require(s.cylinder_diameter > 0,
            fmt::format("'study.cylinder_diameter' must be > 0, got {}", s.cylinder_diameter));
    s.D_over_d = s.cylinder_diameter / c.material.diameter;
  }
  s.box_d = st.numbers<3>("box_d", "[Lx, Ly, Lz] in grain diameters");
  s.depth_over_D = st.number("depth_over_D");
  // Default: the cylinder in the middle of the bed as in the paper's h/D = 16 runs, and at
  // least 4 D above the bottom so that it stays clear of the entrained bottom layer.
  s.axis_height_over_D = st.number("axis_height_over_D", std::max(s.depth_over_D, 4.0));
  s.lid_density_ratio = st.number("lid_density_ratio", s.lid_density_ratio);
  s.U0 = st.number("U0", s.U0);
  s.displacement_D = st.number("displacement_D", s.displacement_D);
  s.steady_after_D = st.number("steady_after_D", s.steady_after_D);
  const std::int64_t seed = st.integer("seed", std::int64_t(s.seed));
  require(seed >= 0, fmt::format("'study.seed' must be >= 0, got {}", seed));
  s.seed = std::uint64_t(seed);
  s.polydispersity = st.number("polydispersity", s.polydispersity);
  if (st.has("packing_file")) {
    const std::string file = st.string("packing_file");
    if (!file.empty())
      s.packing_file = fs::absolute(base_dir / fs::path(file)).lexically_normal();
  }
  s.sample_every = positive_integer(st, "sample_every", s.sample_every);
  s.settle_energy = st.number("settle_energy", s.settle_energy);
  s.settle_damping = st.number("settle_damping", s.settle_damping);
  s.settle_check_every = positive_integer(st, "settle_check_every", s.settle_check_every);
  s.settle_window = positive_integer(st, "settle_window", s.settle_window);
  s.settle_max_steps = positive_integer(st, "settle_max_steps", s.settle_max_steps);
  s.pour_slab_d = st.number("pour_slab_d", s.pour_slab_d);
  s.pour_fill = st.number("pour_fill", s.pour_fill);
  s.pour_energy = st.number("pour_energy", s.pour_energy);
  s.bottom_jitter_d = st.number("bottom_jitter_d", s.bottom_jitter_d);

  const SectionReader fields(root, "fields");
  c.fields.enabled = fields.boolean("enabled", c.fields.enabled);
  const auto grid = fields.numbers<3>(
      "grid", "[nx, ny, nz]",
      {double(c.fields.grid[0]), double(c.fields.grid[1]), double(c.fields.grid[2])});
  for (int a = 0; a < 3; ++a) {
    require(grid[a] == std::floor(grid[a]),
            fmt::format("'fields.grid' element {} must be a whole number, got {}", a, grid[a]));
    require(grid[a] >= 1 && grid[a] <= 4096,
            fmt::format("'fields.grid' element {} must lie in [1, 4096], got {}", a, grid[a]));
    c.fields.grid[a] = std::int64_t(grid[a]);
  }
  c.fields.window_d = fields.number("window_d", c.fields.window_d);
  c.fields.every = positive_integer(fields, "every", c.fields.every);

  const SectionReader out(root, "output");
  c.output.series_every = positive_integer(out, "series_every", c.output.series_every);
  c.output.plots = out.boolean("plots", c.output.plots);
  c.output.angular_stress = out.boolean("angular_stress", c.output.angular_stress);
  c.output.angular_every = positive_integer(out, "angular_every", c.output.angular_every);
  c.output.snapshot_every = out.integer("snapshot_every", c.output.snapshot_every);
  require(c.output.snapshot_every >= 0,
          fmt::format("'output.snapshot_every' must be >= 0 (0: no snapshots), got {}",
                      c.output.snapshot_every));

  read_run_control(root, c.checkpoint, c.checks);

  validate(c);
  if (c.skin == 0)
    c.skin = 0.1 * c.material.diameter;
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

std::string_view mode_name(StudyMode m) {
  switch (m) {
  case StudyMode::free_surface:
    return "free_surface";
  case StudyMode::lid:
    return "lid";
  case StudyMode::lid_no_gravity:
    return "lid_no_gravity";
  }
  return "?";
}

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
  const SectionReader st(root, "study");
  StudyShape shape;
  shape.mode = parse_mode(st.string("mode"));
  const double d = detail::read_material(root).diameter;
  shape.D_over_d = st.has("D_over_d") ? st.number("D_over_d") : st.number("cylinder_diameter") / d;
  shape.depth_over_D = st.number("depth_over_D");
  return shape;
}

std::string to_toml(const StudyConfig &c) {
  std::string s = "# Resolved study configuration: every key with the value in effect.\n";
  if (!c.source.empty())
    s += "# From " + c.source.string() + "\n";
  auto out = std::back_inserter(s);
  const StudySection &st = c.study;
  fmt::format_to(out, "\n[study]\nmode = \"{}\"\n", mode_name(st.mode));
  // D_over_d is the resolved form; cylinder_diameter follows from it and the grain diameter.
  fmt::format_to(out, "D_over_d = {}\n# cylinder_diameter = {} m\n", format_double(st.D_over_d),
                 format_double(st.cylinder_diameter));
  fmt::format_to(out, "box_d = {}\n", format_array(st.box_d));
  fmt::format_to(out, "depth_over_D = {}\naxis_height_over_D = {}\n",
                 format_double(st.depth_over_D), format_double(st.axis_height_over_D));
  fmt::format_to(out, "lid_density_ratio = {}\nU0 = {}\ndisplacement_D = {}\nsteady_after_D = {}\n",
                 format_double(st.lid_density_ratio), format_double(st.U0),
                 format_double(st.displacement_D), format_double(st.steady_after_D));
  fmt::format_to(out, "seed = {}\npolydispersity = {}\npacking_file = {}\nsample_every = {}\n",
                 st.seed, format_double(st.polydispersity), format_string(st.packing_file.string()),
                 st.sample_every);
  fmt::format_to(out,
                 "settle_energy = {}\nsettle_damping = {}\nsettle_check_every = {}\n"
                 "settle_window = {}\nsettle_max_steps = {}\n",
                 format_double(st.settle_energy), format_double(st.settle_damping),
                 st.settle_check_every, st.settle_window, st.settle_max_steps);
  fmt::format_to(out, "pour_slab_d = {}\npour_fill = {}\npour_energy = {}\nbottom_jitter_d = {}\n",
                 format_double(st.pour_slab_d), format_double(st.pour_fill),
                 format_double(st.pour_energy), format_double(st.bottom_jitter_d));
  s += detail::material_toml(c.material);
  fmt::format_to(out, "\n[time]\ndt = {}\n", format_double(c.dt));
  fmt::format_to(out, "\n[neighbor]\nskin = {}\n", format_double(c.skin));
  fmt::format_to(out, "\n[fields]\nenabled = {}\ngrid = [{}, {}, {}]\nwindow_d = {}\nevery = {}\n",
                 c.fields.enabled, c.fields.grid[0], c.fields.grid[1], c.fields.grid[2],
                 format_double(c.fields.window_d), c.fields.every);
  fmt::format_to(out,
                 "\n[output]\nseries_every = {}\nplots = {}\nangular_stress = {}\n"
                 "angular_every = {}\nsnapshot_every = {}\n",
                 c.output.series_every, c.output.plots, c.output.angular_stress,
                 c.output.angular_every, c.output.snapshot_every);
  s += run_control_toml(c.checkpoint, c.checks);
  return s;
}

} // namespace granlift
