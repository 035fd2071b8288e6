#pragma once
// The lift-study configuration (`granlift run STUDY.toml` with a [study] section; physics.md §3-4):
// TOML parsed once into typed, validated structs, with the same strictness as the generic run
// config (io/config.hpp): unknown keys are errors with the nearest key suggested, wrong types
// and non-physical values are refused with a message naming the key.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "granlift/core/material.hpp"
#include "granlift/core/size_distribution.hpp"
#include "granlift/io/config.hpp"

namespace granlift {

// physics.md §3 modes (paper Sec. III A).
enum class StudyMode {
  free_surface,   // no lid; h~ = h
  lid,            // heavy lid, gravity on all grains; h~ = h + (pi d / 6)(rho*_g / rho)
  lid_no_gravity, // heavy lid, bulk gravity off after settling; h~ = (pi d / 6)(rho*_g / rho)
};
std::string_view mode_name(StudyMode m);
inline bool has_lid(StudyMode m) { return m != StudyMode::free_surface; }

struct StudySection {
  StudyMode mode = StudyMode::lid;
  double D_over_d = 0;                  // D/d; exactly one of D_over_d, cylinder_diameter
  double cylinder_diameter = 0;         // D [m]; the resolved value is always filled
  std::array<double, 3> box_d{0, 0, 0}; // [Lx, Ly, Lz] in grain diameters
  double depth_over_D = 0;              // target h/D: free surface above the axis
  double axis_height_over_D = 0;        // axis above the box floor z = 0, in D
  double lid_density_ratio = 100;       // rho*_g / rho_g (lid modes; paper 60-210)
  double U0 = 0.02;                     // drive speed of the bottom (and lid) [m/s]
  double displacement_D = 10;           // N_D: relative displacement of the drive, in D
  double steady_after_D = 2;            // start of the steady window, in D
  std::uint64_t seed = 1;               // std::mt19937_64 seed (bottom jitter, pouring)
  // The bulk grains' diameters (core/size_distribution.hpp): uniform in d [1 - p, 1 + p] with
  // p = polydispersity, or d (1 + s z) with z a standard normal truncated to |z| <= size_cut
  // and s = size_std.
  SizeLaw size_distribution = SizeLaw::uniform;
  double polydispersity = 0;
  double size_std = 0;
  double size_cut = 2;
  SizeDistribution bulk_sizes() const {
    return {size_distribution,
            size_distribution == SizeLaw::uniform ? polydispersity : size_std, size_cut};
  }
  std::filesystem::path packing_file;   // reuse a saved packing (absolute; empty: build one)
  std::int64_t sample_every = 100;      // steps between rows of forces.csv
  // Settling (physics.md §3 step 6): kinetic energy per mobile grain, in units of m g d (m, d of a
  // bulk grain), below settle_energy over settle_window consecutive checks every
  // settle_check_every steps; at most settle_max_steps (then a warning, and the run goes on).
  // While the energy is above the threshold, the fraction settle_damping of every mobile grain's
  // velocity is removed at each check (a preparation aid against the weakly damped vertical
  // mode of the bed and lid; never during the drive; 0 turns it off).
  double settle_energy = 1e-5;
  double settle_damping = 0.1;
  std::int64_t settle_check_every = 200;
  std::int64_t settle_window = 10;
  std::int64_t settle_max_steps = 400000;
  // Pouring: each pass inserts grains at random, non-overlapping positions in a slab of
  // pour_slab_d grain diameters above the bed, up to a solid fraction pour_fill, and runs until
  // the kinetic energy per grain falls below pour_energy (m g d units).
  double pour_slab_d = 30;
  double pour_fill = 0.3;
  double pour_energy = 1e-3;
  // Friction coefficient of the grains while they are poured (not given: material.friction,
  // filled in by the parser); restored to material.friction before the lid and the settling.
  // A lower one packs the bed denser (0: close to random close packing).
  double pour_friction = Material{}.friction;
  // The grains' rolling resistance while they are poured (not given: material.rolling_friction,
  // filled in by the parser), restored with the friction: 0 pours the bed of a rolling-resistant
  // material as the paper's model would, so that only the flow feels it.
  double pour_rolling_friction = Material{}.rolling_friction;
  double bottom_jitter_d = 0.1; // bottom spheres' random z offsets, uniform in [0, j d]
};

// Coarse-grained fields (physics.md §4, measure/coarse_grain.hpp).
struct FieldsSection {
  bool enabled = true;
  std::array<std::int64_t, 3> grid{120, 3, 120}; // points along x, y, z
  double window_d = 1.0;                         // R in grain diameters (physics.md §4: R = d)
  std::int64_t every = 100;                      // steps between samples in the steady window
};

struct StudyOutputSection {
  std::int64_t series_every = 1000; // steps between rows of series.csv (all phases)
  bool plots = true;                // call analysis/plot_run.py at the end when available
  bool angular_stress = true;       // stress_angular.csv (M = 64, 8 degrees)
  std::int64_t angular_every = 10;  // steps between angular-stress samples (steady window)
  // Drive steps between particle snapshots for ParaView (io/snapshot.hpp: snapshots/ and
  // snapshots.xdmf), the first at the start of the drive; 0: none.
  std::int64_t snapshot_every = 0;
};

struct StudyConfig {
  StudySection study;
  Material material;
  TimeConfig time;         // [time] dt; steps stays 0 (the drive's length is displacement_D)
  NeighborConfig neighbor; // [neighbor] skin, resolved to 0.1 d when 0
  FieldsSection fields;
  StudyOutputSection output;
  CheckpointSection checkpoint;
  ChecksSection checks;
  std::filesystem::path source; // the config file (empty for text)
  // Not errors, but worth telling (e.g. a drive longer than the box, physics.md §3 step 9).
  std::vector<std::string> warnings;
};

// Whether a TOML file (after overrides) holds a [study] section; false if it cannot be read
// or parsed (the generic loader then reports the problem).
bool is_study_config(const std::filesystem::path &file,
                     const std::vector<std::string> &overrides = {});

StudyConfig load_study_config(const std::filesystem::path &file,
                              const std::vector<std::string> &overrides = {});
// Same, from TOML text; relative paths resolve against `base_dir`.
// A resolved config written by this granlift or an earlier one (a checkpoint's, a campaign
// case's config.toml), as this version reads it: keys added since take their defaults; none if
// it no longer reads.
std::optional<StudyConfig> reread_study_config(const std::string &resolved_toml);

StudyConfig parse_study_config(const std::string &toml_text, const std::filesystem::path &base_dir,
                               const std::vector<std::string> &overrides = {});

// What a campaign needs of a config before its own keys make it valid (io/campaign_config.hpp):
// the mode, D/d and h/D after the overrides, read without the config's checks.
struct StudyShape {
  StudyMode mode = StudyMode::lid;
  double D_over_d = 0, depth_over_D = 0;
};
StudyShape read_study_shape(const std::string &toml_text, const std::vector<std::string> &overrides);

// Every key with its resolved value, as TOML (config.resolved.toml); reads back to the same
// StudyConfig. The keys and their meaning: io/config_keys.hpp (`granlift keys`).
std::string to_toml(const StudyConfig &cfg);

} // namespace granlift
