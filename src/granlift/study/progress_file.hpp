#pragma once
// A run's progress file, `progress.json` in its run folder: the phase under way and how far it
// is, rewritten atomically with every progress line of the log (study/log.hpp), so that a
// campaign (campaign/campaign.hpp) can say how far each running case is without parsing logs.
//
//   {"phase": "drive", "done": 1200, "total": 4000, "elapsed_s": 63.1, "left_s": 147.2}
//
// `done` and `total` count the phase's own unit (steps of a pass, of settling or of the drive);
// the drive's total is exact, the preparation's totals are upper bounds (a pass or settling ends
// when the bed comes to rest). A resumed run continues the count of the run it resumes.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace granlift::study {

struct ProgressRecord {
  std::string phase;          // the progress line's label: "drive", "pour pass 2", "settle", ...
  std::int64_t done = 0;      // of `total`
  std::int64_t total = 0;
  double elapsed_s = 0;       // in this phase, this session
  double left_s = 0;          // estimated from this session's rate
};

// The phase of the study's drive, whose total is exact.
inline constexpr const char *kDrivePhase = "drive";

// Writes `record` to `file` atomically.
void write_progress(const std::filesystem::path &file, const ProgressRecord &record);

// The record in `file`; nothing when there is none or it cannot be read (a run that has not
// printed a progress line yet, or a file from another program).
std::optional<ProgressRecord> read_progress(const std::filesystem::path &file);

} // namespace granlift::study
