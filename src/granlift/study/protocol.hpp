#pragma once
// The study protocol of physics.md §3 (paper Sec. III A), phase by phase:
//   1. bottom monolayer of fixed spheres; pour grains until the surface reaches the axis;
//   2. insert the cylinder (remove the grains it overlaps); pour up to h above the axis;
//   3. optional heavy lid (square lattice, spacing d, density rho*_g);
//   4. settle (kinetic energy criterion below), then (lid_no_gravity) bulk gravity off;
//   5. drive: bottom and lid at (U0, 0, 0) for displacement_D diameters (study/runner).
// Groups: kBulk (free, gravity), kBottom (prescribed velocity, 0 until the drive),
// kLid (x, y velocity imposed, z free, no rotation; gravity on in every mode).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/geometry/obstacles.hpp"
#include "granlift/io/study_config.hpp"
#include "granlift/simulation.hpp"
#include "granlift/study/log.hpp"

namespace granlift::study {

inline constexpr std::uint8_t kBulk = 0, kBottom = 1, kLid = 2;

// Lengths of the study in metres, from the config.
struct StudyGeometry {
  Box box;
  double d = 0, D = 0, R = 0; // grain and cylinder diameters, cylinder radius
  double Lx = 0, Ly = 0, Lz = 0;
  double cx = 0, cz = 0;     // axis position (x, z); the axis runs along y
  double target_surface = 0; // cz + h
  double floor = 0;          // top of the bottom monolayer (nominal: d)
  Cylinder cylinder() const { return Cylinder{cx, cz, R}; }
};
StudyGeometry study_geometry(const StudyConfig &cfg);

// Which ids are which: what a saved packing needs besides the particle CSV.
struct PackingInfo {
  std::int64_t bottom_begin = 0, bottom_end = 0; // ids [begin, end) of the bottom layer
  std::int64_t lid_begin = 0, lid_end = 0;       // ids of the lid (empty range: none)
  std::int64_t next_id = 0;                      // first unused id
  bool has_cylinder = false;
  bool has_lid() const { return lid_end > lid_begin; }
};

// The bed being built or driven, with the bookkeeping of the run: particle-steps for the
// throughput, and the engine's series.csv rows every `series_every` steps of every phase.
struct Bed {
  Simulation sim;
  PackingInfo info;
  std::mt19937_64 rng;
  std::int64_t series_every = 0; // 0: no series rows
  std::string series;            // rows of io/series.hpp, header included
  double particle_steps = 0;
  bool settled = false; // whether the last settle() of prepare_bed met its criterion
  bool exact_packing = false; // restored from packing.h5: settled already, history included

  // Called by the protocol at every check of pouring and settling and by the runner after
  // every drive step, with the loop's state up to date: where the runner writes checkpoints
  // and looks for a blow-up (study/runner.cpp).
  std::function<void()> at_check;

  Bed(Simulation s, PackingInfo i, std::uint64_t seed);
  void check_point() {
    if (at_check) at_check();
  }
  void step();
  void run(std::int64_t steps);
  // Header and a row for the current state; then a row every `every` steps.
  void start_series(std::int64_t every);
};

// The set-up of the study's simulation: box, material, dt, gravity, skin, the three groups
// and the safety floor (below).
SimulationSetup study_setup(const StudyConfig &cfg, const StudyGeometry &geo);

// A simulation of the study's box, material, dt and groups, holding `particles`; a plane at
// z = 0 below the bottom layer is a safety floor only (no grain touches it unless one slips
// through the bottom layer: series.csv's bottom columns show it). With a `domain`, this
// process's part of the box (every part given the same particles; domain.hpp).
Simulation make_study_simulation(const StudyConfig &cfg, const StudyGeometry &geo,
                                 Particles particles, Domain *domain = nullptr);

// Step 1: the bottom monolayer, a square lattice of spheres of diameter d with spacing
// Lx / floor(Lx / d) >= d (touching neighbours when Lx, Ly are whole numbers of d), centres at
// z = d/2 + u j d with u uniform in [0, 1] and j = bottom_jitter_d: a rough bottom whose
// hollows lock the first layer of grains and entrain the bed.
Bed make_bottom(const StudyConfig &cfg, const StudyGeometry &geo, Domain *domain = nullptr);

// Kinetic energy per grain (all but the bottom layer) in units of m g d of a bulk grain.
double energy_per_grain(const Bed &bed, const StudyConfig &cfg);

// Where a pouring is: the state a checkpoint keeps to continue it exactly.
struct PourState {
  int pass = 0;         // passes begun
  bool in_pass = false; // grains of pass `pass` inserted and landing
  double phi_est = 0.6; // solid fraction assumed for sizing a pass
  std::int64_t steps = 0, fall_steps = 0;
  std::int64_t below = 0; // consecutive checks below pour_energy
  std::int64_t inserted = 0, wanted = 0;
  double z_lo = 0, z_hi = 0, surface_before = 0;
};

// Random sequential insertion, a pouring pass's grains: up to `wanted` grains of the study's
// sizes in the slab [z_lo, z_hi], apart from each other, from the grains already there and from
// the cylinder, placed by bed.rng. Each grain's size is drawn once and kept until a place is
// found for it, so that the inserted sizes are the law's. Returns them (not yet in the bed).
Particles random_grains(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, double z_lo,
                        double z_hi, std::size_t wanted);

// Pouring (steps 1-2): passes of random insertion into a slab above the bed (non-overlapping
// positions, std::mt19937_64 seeded with study.seed), each sized for the grains still missing
// and run until the grains have landed (energy per grain below pour_energy after at least the
// free-fall time of the slab). Stops when the surface is within d/2 of `target_z`. Continues
// from `state` (a fresh PourState to begin); calls bed.check_point() at every check.
void pour_to(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, double target_z,
             StudyLog &log, const std::string &label, PourState &state);

// Step 2: remove the grains the cylinder overlaps and insert it. Returns the grains removed.
std::size_t insert_cylinder(Bed &bed, const StudyGeometry &geo, StudyLog &log);

// Step 3: the heavy lid, a square lattice of spacing Lx / floor(Lx / d) (d for whole-number
// boxes), each sphere set down just above the bed under it (at rest, velocity 0 until the
// drive). Returns the lid's load on the bed, sum m g / (Lx Ly) [Pa].
double place_lid(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log);

// Step 4: run until the energy per grain has stayed below `threshold` (m g d units) for
// study.settle_window checks, one every study.settle_check_every steps, or until
// study.settle_max_steps (then `settled` is false and a warning is logged). Continues from
// `state` (a fresh SettleState to begin); calls bed.check_point() at every check.
struct SettleState {
  std::int64_t steps = 0;
  std::vector<double> recent; // energies of the last settle_window checks
};
struct SettleResult {
  std::int64_t steps = 0;
  double energy = 0;
  bool settled = false;
};
SettleResult settle(Bed &bed, const StudyConfig &cfg, double threshold, StudyLog &log,
                    const std::string &label, SettleState &state);
SettleResult settle(Bed &bed, const StudyConfig &cfg, double threshold, StudyLog &log,
                    const std::string &label);

// lid_no_gravity: gravity off for the bulk and the bottom, on for the lid.
void switch_off_bulk_gravity(Simulation &sim);

// Start the drive: bottom and lid velocity (U0, 0, 0).
void start_drive(Simulation &sim, double U0);

// The derived quantities of physics.md §3-4 for the current bed.
struct BedMeasure {
  double surface = 0;         // free surface of the bulk grains [m]
  double phi_bulk = 0;        // bulk solid fraction (away from bottom, surface and cylinder)
  double rho_bulk = 0;        // phi rho_g [kg/m^3]
  double h = 0;               // surface - cz [m]
  double lid_load = 0;        // lid weight per area [Pa]
  double h_tilde = 0;         // effective depth (physics.md §3 per mode) [m]
  double P0 = 0;              // rho g h~ [Pa]
  double inertial_number = 0; // (U0 / D) d / sqrt(P0 / rho_g)
  std::size_t bulk = 0, bottom = 0, lid = 0;
};
BedMeasure measure_bed(const Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo);

// Steps 1-4 (up to, not including, the bulk-gravity switch of lid_no_gravity), from scratch
// or from study.packing_file (adding a lid if the mode needs one the packing lacks), as a
// sequence of stages that a checkpoint can stop between or inside (pouring, settling).
// The stages of prepare_bed, in order. A loaded packing goes from bottom (where it is loaded)
// to lid.
enum class PrepareStage : int {
  bottom,          // the fixed bottom monolayer, or the packing file
  pour_to_axis,    // pour up to the cylinder's axis
  insert_cylinder, // remove the grains in its place, add it
  pour_to_h,       // pour up to the bed's surface
  lid,             // place the lid (lid modes)
  settle,          // let the bed come to rest
  done,
};

struct PrepareState {
  PrepareStage stage = PrepareStage::bottom; // the next stage to run
  PourState pour;
  SettleState settle;
};
// Runs the stages from state.stage on; `bed` is empty at stage 0 and filled by it (on
// `domain`'s part of the box, if any). On the parts of a decomposed box every part runs the
// same stages: each look at the whole bed (levels, pouring, the lid) sees every grain
// (Simulation::all_particles), so every part draws and adds the same grains.
void prepare_bed(std::optional<Bed> &bed, const StudyConfig &cfg, const StudyGeometry &geo,
                 StudyLog &log, PrepareState &state,
                 const std::function<void(Bed &)> &on_new_bed = {}, Domain *domain = nullptr);
// Without checkpoints: the bed prepared from scratch or from the packing file.
Bed prepare_bed(const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log);

} // namespace granlift::study
