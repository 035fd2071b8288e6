#pragma once
// The `granlift run` configuration: TOML parsed once into typed, validated structs (README).
// Strings stop here: nothing past this header sees a TOML node.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/core/material.hpp"

namespace granlift {

struct DomainConfig {
  std::array<double, 2> x{0, 0}, y{0, 0}, z{0, 0};  // [lo, hi] in m; x, y periodic
};

struct TimeConfig {
  double dt = 1e-5;        // [s]
  double dt_over_rayleigh = 0;  // when given, dt is this fraction of the Rayleigh time; once
                                // read, dt / T_R
  std::int64_t steps = 0;  // number of steps to run
};

struct BottomWallConfig {
  double z = 0;                             // plane height [m], normal +z
  std::array<double, 3> velocity{0, 0, 0};  // in-plane velocity [m/s]; z component must be 0
};

struct CylinderConfig {
  std::array<double, 2> center{0, 0};  // (x, z) of the axis [m]; the axis runs along y
  double diameter = 0;                 // D [m]
};

struct NeighborConfig {
  double skin = 0;  // Verlet skin [m]; 0 in the file means the default 0.1 d
};

struct GravityConfig {
  std::array<double, 3> g{0, 0, -kGravity}; // [m/s^2]
};

struct ParticlesConfig {
  std::filesystem::path file; // absolute, resolved against the config's folder
};

struct OutputConfig {
  std::int64_t series_every = 1000; // steps between rows of series.csv
  std::int64_t snapshot_every = 0;  // steps between particle snapshots (io/snapshot.hpp); 0: none
};

// Checkpoints of a run (generic or study): checkpoint.h5 in the run folder, rewritten
// atomically ([checkpoint] in both configs).
struct CheckpointSection {
  std::int64_t every = 20000; // steps between checkpoints; 0: none (SIGINT/SIGTERM still write one)
  bool keep = false;          // keep checkpoint.h5 after the run has finished
};

// Blow-up detection (Simulation::inspect, check_sound in run_control.hpp; [checks] in both
// configs): the run stops with a diagnostic and keeps its last good checkpoint when the state
// is no longer physics; the first check to find a contact deeper than warn_overlap_d logs a
// warning with its step, once, and the run goes on.
struct ChecksSection {
  std::int64_t every = 200;             // steps between checks
  double max_overlap_d = kOverlapLimit; // where a run stops: overlap / smaller diameter
  double warn_overlap_d = 0.1;          // where the log warns once (Hertz's small strains left)
};


struct RunConfig {
  DomainConfig domain;
  Material material;
  TimeConfig time;
  GravityConfig gravity;
  ParticlesConfig particles;
  std::optional<BottomWallConfig> bottom_wall;
  std::optional<CylinderConfig> cylinder;
  NeighborConfig neighbor;
  OutputConfig output;
  CheckpointSection checkpoint;
  ChecksSection checks;
};

// Parse and validate a run config. `overrides` are "section.key=value" strings applied before
// validation (value parsed as a TOML value, e.g. 1e-5, [0,1], "file.csv"). Throws InputError
// naming the offending key (with the nearest valid key for a misspelling).
RunConfig load_run_config(const std::filesystem::path &file,
                          const std::vector<std::string> &overrides = {});
// Same, from TOML text; relative paths resolve against `base_dir`.
RunConfig parse_run_config(const std::string &toml_text, const std::filesystem::path &base_dir,
                           const std::vector<std::string> &overrides = {});

// Every key with its resolved value, as TOML (written into the run folder); reads back to the
// same RunConfig.
std::string to_toml(const RunConfig &cfg);

} // namespace granlift
