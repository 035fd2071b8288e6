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
#include <vector>

#include "granlift/io/study_config.hpp"
#include "granlift/measure/angular_stress.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {

inline constexpr const char *kCheckpointFormat = "granlift-study-checkpoint";
inline constexpr std::uint64_t kCheckpointVersion = 3; // 3: pairs.nft_x.. (were pairs.cx..)

struct ForceRow {
  std::int64_t step;
  double time, displacement, drag, lift, force_y;
  std::int64_t contacts;
};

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
  std::vector<ForceRow> rows;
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

void write_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                      const RunState &run, const Bed &bed, const AngularStress *angular,
                      const FieldGrid *fields);
// Throws InputError naming the file when it cannot be read, is damaged (checksum), or was
// written for another config (the first differing line is named).
Checkpoint read_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                           const StudyGeometry &geo);

} // namespace granlift::study
