#pragma once
// The study's checkpoint (README, checkpoint.h5 in the run folder): everything a run needs
// to continue bitwise from where it stopped. An Archive (io/archive.hpp: HDF5, format name,
// version, checksum, written atomically) holding
//   config          the resolved config text; a resume must give the same
//   run             the protocol's position (JSON: phase, stage, pouring and settling loop
//                   state, the measured bed, drive counters, RNG state, group id ranges)
//   series          the engine's series.csv rows so far
//   rows.*          forces.csv rows so far
//   angular.*       the angular-stress sums, fields.sums the coarse-graining sums
//   sim.*           the engine state (io/state_archive.hpp)
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "granlift/core/record.hpp"

#include "granlift/io/study_config.hpp"
#include "granlift/measure/angular_stress.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {

inline constexpr const char *kCheckpointFormat = "granlift-study-checkpoint";
inline constexpr std::uint64_t kCheckpointVersion = 3; // 3: pairs.nft_x.. (were pairs.cx..)

// One sample of the cylinder's force in the drive.
struct ForceRow {
  std::int64_t step;
  double time, displacement, drag, lift, force_y;
  std::int64_t contacts;
};

// The samples of the drive (forces.csv, the checkpoint's rows.*), fields in Fields<ForceRows>.
struct ForceRows {
  std::vector<std::int64_t> step;
  std::vector<double> time, displacement, drag, lift, force_y;
  std::vector<std::int64_t> contacts;

  std::size_t size() const { return step.size(); }
  bool empty() const { return step.empty(); }
  void push_back(const ForceRow &r) {
    step.push_back(r.step), time.push_back(r.time), displacement.push_back(r.displacement);
    drag.push_back(r.drag), lift.push_back(r.lift), force_y.push_back(r.force_y);
    contacts.push_back(r.contacts);
  }
  ForceRow operator[](std::size_t k) const {
    return {step[k], time[k], displacement[k], drag[k], lift[k], force_y[k], contacts[k]};
  }
  ForceRow back() const { return (*this)[size() - 1]; }
};

} // namespace granlift::study

template <> struct granlift::Fields<granlift::study::ForceRows> {
  using F = granlift::study::ForceRows;
  static constexpr auto all = std::tuple{
      Field<F, std::int64_t>{&F::step, {"step", "", "steps since the drive began"}},
      Field<F, double>{&F::time, {"time", "s", "time since the drive began"}},
      Field<F, double>{&F::displacement, {"displacement", "D", "U0 t / D"}},
      Field<F, double>{&F::drag, {"drag", "N", "x force of the grains on the cylinder"}},
      Field<F, double>{&F::lift, {"lift", "N", "z force of the grains on the cylinder"}},
      Field<F, double>{&F::force_y, {"force_y", "N", "y force of the grains on the cylinder"}},
      Field<F, std::int64_t>{&F::contacts, {"contacts", "", "grains touching the cylinder"}},
  };
};

namespace granlift::study {

// The phases of a study run, in order.
enum class RunPhase : int {
  prepare,           // the bed (PrepareState)
  settle_no_gravity, // lid_no_gravity: settle again without bulk gravity
  drive,             // the drive and its measurements
  results,           // the statistics and the output files
};

// Where the run is, besides the bed.
struct RunState {
  RunPhase phase = RunPhase::prepare;
  PrepareState prepare;
  SettleState settle_no_gravity;
  bool settled = true;
  BedMeasure measure;                         // of the bed before the drive
  std::int64_t n_drive = 0, step0 = 0, k = 0; // drive length, its first step, steps done
  ForceRows rows;
  double particle_steps_drive0 = 0;
  double wall_before = 0, drive_wall_before = 0; // wall seconds of earlier sessions
  HealthRecord health;                           // what the blow-up checks have seen
};

struct Checkpoint {
  RunState run;
  std::optional<Bed> bed;
  std::optional<AngularStress::Sums> angular;
  std::optional<std::vector<double>> field_sums;
  long field_samples = 0;
};

// On the parts of a decomposed box: collective (the whole box's state), the lead part writes.
void write_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                      const RunState &run, const Bed &bed, const AngularStress *angular,
                      const FieldGrid *fields);
// Throws InputError naming the file when it cannot be read, is damaged (checksum), or was
// written for another config (the first differing line is named). With a `domain`, the bed
// is this process's part of the box, whatever number of parts wrote the checkpoint.
Checkpoint read_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                           const StudyGeometry &geo, Domain *domain = nullptr);

} // namespace granlift::study
