#include "granlift/io/config.hpp"

#include <cmath>
#include <iterator>
#include <string_view>
#include <utility>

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

// The one list of valid sections and keys; unknown-key checks and suggestions read it, so a key
// added to the parser below must be added here too.
const ConfigSchema &schema() {
  static const ConfigSchema s = {
      {"domain", {"x", "y", "z"}},
      {"material", {"diameter", "density", "young", "poisson", "restitution", "friction"}},
      {"time", {"dt", "steps"}},
      {"gravity", {"g"}},
      {"particles", {"file"}},
      {"bottom_wall", {"z", "velocity"}},
      {"cylinder", {"center", "diameter"}},
      {"neighbor", {"skin"}},
      {"output", {"every", "snapshot_every"}},
      kCheckpointSchema,
      kChecksSchema,
  };
  return s;
}

void validate(const RunConfig &c) {
  const std::pair<const char *, const std::array<double, 2> *> axes[] = {
      {"x", &c.domain.x}, {"y", &c.domain.y}, {"z", &c.domain.z}};
  for (const auto &[name, range] : axes)
    require((*range)[0] < (*range)[1], fmt::format("'domain.{}' must have lo < hi, got [{}, {}]",
                                                   name, (*range)[0], (*range)[1]));

  validate_material_and_dt(c.material, c.time.dt);

  require(c.time.steps >= 0, fmt::format("'time.steps' must be >= 0, got {}", c.time.steps));
  // A stable explicit DEM step resolves the Rayleigh wave crossing a grain; 0.2 T_R is the

  require(c.neighbor.skin >= 0,
          fmt::format("'neighbor.skin' must be >= 0, got {}", c.neighbor.skin));
  require(c.output.every > 0, fmt::format("'output.every' must be > 0, got {}", c.output.every));
  require(c.output.snapshot_every >= 0,
          fmt::format("'output.snapshot_every' must be >= 0 (0: no snapshots), got {}",
                      c.output.snapshot_every));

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
    const double R = 0.5 * cy.diameter;
    require(cy.center[1] - R >= c.domain.z[0] && cy.center[1] + R <= c.domain.z[1],
            fmt::format("'cylinder' of diameter {} at z = {} reaches outside the domain z range "
                        "[{}, {}]",
                        cy.diameter, cy.center[1], c.domain.z[0], c.domain.z[1]));
    if (c.bottom_wall)
      require(cy.center[1] - R > c.bottom_wall->z,
              fmt::format("'cylinder' of diameter {} at z = {} cuts the bottom wall at z = {}",
                          cy.diameter, cy.center[1], c.bottom_wall->z));
    // Grain-cylinder contacts use the nearest periodic image along x: a grain must never touch
    // two images at once.
    const double Lx = c.domain.x[1] - c.domain.x[0];
    require(cy.diameter + c.material.diameter <= Lx,
            fmt::format("'cylinder.diameter' = {} m does not fit the periodic domain: diameter + "
                        "grain diameter = {} m exceeds Lx = {} m",
                        cy.diameter, cy.diameter + c.material.diameter, Lx));
  }
}

RunConfig convert(const toml::table &root, const fs::path &base_dir) {
  detail::check_known_keys(root, schema());
  RunConfig c;

  const SectionReader domain(root, "domain");
  c.domain.x = domain.numbers<2>("x", "[lo, hi]");
  c.domain.y = domain.numbers<2>("y", "[lo, hi]");
  c.domain.z = domain.numbers<2>("z", "[lo, hi]");

  c.material = detail::read_material(root);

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
  const SectionReader out(root, "output");
  c.output.every = out.integer("every", c.output.every);
  c.output.snapshot_every = out.integer("snapshot_every", c.output.snapshot_every);
  read_run_control(root, c.checkpoint, c.checks);

  validate(c);
  if (c.neighbor.skin == 0) c.neighbor.skin = 0.1 * c.material.diameter;
  return c;
}

RunConfig parse_impl(std::string_view text, std::string_view source, const fs::path &base_dir,
                     const std::vector<std::string> &overrides) {
  toml::table root = detail::parse_toml(text, source);
  for (const std::string &ov : overrides) detail::apply_override(root, ov, schema());
  return convert(root, base_dir);
}

} // namespace

RunConfig load_run_config(const std::filesystem::path &file,
                          const std::vector<std::string> &overrides) {
  const std::string text = detail::read_config_text(file);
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
  s += detail::material_toml(c.material);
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
  fmt::format_to(out, "\n[output]\nevery = {}\nsnapshot_every = {}\n", c.output.every,
                 c.output.snapshot_every);
  s += run_control_toml(c.checkpoint, c.checks);
  return s;
}

} // namespace granlift
