#pragma once
// summary.json: a study's results, one table of keys (name, unit, meaning, value) from which
// the file is written and `granlift keys summary` (the README's summary table) is printed.
// Also the steady statistics of the drive (physics.md §4) it reports.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "granlift/io/study_config.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/checkpoint.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {

// The paper's box (Sec. III A), in grain diameters.
inline constexpr double kPaperBox[3] = {140, 10, 120};

struct MeanStd {
  double mean = 0, std = 0;
  double sem = 0; // standard error of the mean from 10 block means (correlated samples)
};

struct SteadyStats {
  MeanStd drag, lift, force_y, contacts;
  std::size_t samples = 0;
};
// The steady averages over the rows at or after steady_after_D (row 0, the bed at rest, left
// out).
SteadyStats steady_stats(const ForceRows &rows, double steady_after_D);

// The angular stress's summary numbers (measure/angular_stress.hpp).
struct AngularSummary {
  double front = 0, rear = 0; // sigma_n(0) / P0, sigma_n(pi) / P0
  double eq4 = 0;             // Eq. (4)'s lift / buoyancy from sigma_n / P0
  std::int64_t samples = 0;
};

// What summary.json is made from.
struct SummaryInputs {
  const StudyConfig &cfg;
  const StudyGeometry &geo;
  const BedMeasure &bed;   // measured before the drive
  const BedMeasure &after; // after it
  const SteadyStats &steady;
  double steady_end_D;
  std::size_t particles;
  std::int64_t steps, drive_steps;
  double wall, drive_wall, particle_steps;
  double drive_particle_steps_per_s;
  int threads;
  int ranks;  // MPI ranks (1: one process)
  bool settled;
  const HealthRecord &health;
  std::optional<AngularSummary> angular;     // absent: no angular samples (no key written)
  std::optional<std::int64_t> fields_samples; // absent: no field samples
};

struct SummaryKey {
  std::string_view key, unit, doc;
  // The value; a null json leaves the key out (an optional measurement not made).
  std::function<nlohmann::json(const SummaryInputs &)> value;
};

const std::vector<SummaryKey> &summary_keys();
nlohmann::json summary_json(const SummaryInputs &in);
// A Markdown table of the keys, one row each: | key | meaning | unit | (`granlift keys summary`).
std::string summary_keys_markdown();

} // namespace granlift::study
