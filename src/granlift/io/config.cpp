#include "granlift/io/config.hpp"

#include <cmath>
#include <iterator>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "granlift/io/config_table.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/toml_util.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;
using namespace detail;

const std::vector<Field<DomainConfig>> &domain_fields() {
  static const std::vector<Field<DomainConfig>> f = {
      field(&DomainConfig::x, "x", {.unit = "m", .doc = "[lo, hi] along x (periodic)", .need = Need::required}),
      field(&DomainConfig::y, "y", {.unit = "m", .doc = "[lo, hi] along y (periodic)", .need = Need::required}),
      field(&DomainConfig::z, "z", {.unit = "m", .doc = "[lo, hi] along z (bounded)", .need = Need::required}),
  };
  return f;
}

const std::vector<Field<TimeConfig>> &time_fields() {
  static const std::vector<Field<TimeConfig>> f = {
      dt_field(),
      dt_over_rayleigh_field(),
      field(&TimeConfig::steps, "steps",
            {.doc = "number of steps to run", .bounds = at_least(0), .need = Need::required}),
  };
  return f;
}

const std::vector<Field<GravityConfig>> &gravity_fields() {
  static const std::vector<Field<GravityConfig>> f = {
      field(&GravityConfig::g, "g", {.unit = "m/s^2", .doc = "[gx, gy, gz]"}),
  };
  return f;
}

const std::vector<Field<ParticlesConfig>> &particles_fields() {
  static const std::vector<Field<ParticlesConfig>> f = {
      field(&ParticlesConfig::file, "file",
            {.doc = "particle state CSV, relative to the config file", .need = Need::required}),
  };
  return f;
}

const std::vector<Field<BottomWallConfig>> &bottom_wall_fields() {
  static const std::vector<Field<BottomWallConfig>> f = {
      field(&BottomWallConfig::z, "z", {.unit = "m", .doc = "height of the plane (normal +z)", .need = Need::required}),
      field(&BottomWallConfig::velocity, "velocity",
            {.unit = "m/s", .doc = "[vx, vy, 0]: the plane moves in itself"}),
  };
  return f;
}

const std::vector<Field<CylinderConfig>> &cylinder_fields() {
  static const std::vector<Field<CylinderConfig>> f = {
      field(&CylinderConfig::center, "center",
            {.unit = "m", .doc = "[x, z] of the fixed axis (along y)", .need = Need::required}),
      field(&CylinderConfig::diameter, "diameter",
            {.unit = "m", .doc = "cylinder diameter D", .bounds = positive(), .need = Need::required}),
  };
  return f;
}

const std::vector<Field<OutputConfig>> &output_fields() {
  static const std::vector<Field<OutputConfig>> f = {
      series_every_field<OutputConfig>(),
      field(&OutputConfig::snapshot_every, "snapshot_every",
            {.doc = "steps between particle snapshots (0: none)",
             .bounds = at_least(0, "(0: no snapshots)")}),
  };
  return f;
}

// The sections of a run config, in the order config.resolved.toml writes them.
const Sections<RunConfig> &sections() {
  static const Sections<RunConfig> s = {
      section("domain", &RunConfig::domain, domain_fields()),
      section("material", &RunConfig::material, material_fields()),
      section("time", &RunConfig::time, time_fields()),
      section("gravity", &RunConfig::gravity, gravity_fields()),
      section("particles", &RunConfig::particles, particles_fields()),
      section("bottom_wall", &RunConfig::bottom_wall, bottom_wall_fields()),
      section("cylinder", &RunConfig::cylinder, cylinder_fields()),
      section("neighbor", &RunConfig::neighbor, neighbor_fields()),
      section("output", &RunConfig::output, output_fields(), {{"every", "series_every"}}),
      section("checkpoint", &RunConfig::checkpoint, checkpoint_fields()),
      section("checks", &RunConfig::checks, checks_fields()),
  };
  return s;
}

const ConfigSchema &schema() {
  static const ConfigSchema s = schema_of(sections());
  return s;
}

// Checks between keys; each key's own bounds are in its table.
void validate(const RunConfig &c) {
  const std::pair<const char *, const std::array<double, 2> *> axes[] = {
      {"x", &c.domain.x}, {"y", &c.domain.y}, {"z", &c.domain.z}};
  for (const auto &[name, range] : axes)
    require((*range)[0] < (*range)[1], fmt::format("'domain.{}' must have lo < hi, got [{}, {}]",
                                                   name, (*range)[0], (*range)[1]));
  validate_dt(c.material, c.time.dt);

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
  check_known_keys(root, schema());
  RunConfig c;
  read_sections(root, base_dir, sections(), c);
  resolve_dt(SectionReader(root, "time"), c.material, c.time);
  validate(c);
  if (c.neighbor.skin == 0)
    c.neighbor.skin = 0.1 * c.material.diameter;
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
  return "# Resolved run configuration: every key with the value in effect.\n" +
         sections_text(sections(), c);
}

std::vector<ConfigKey> run_config_keys() { return keys_of(sections()); }

} // namespace granlift
