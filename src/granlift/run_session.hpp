#pragma once
// What every run does around its protocol, generic runs and studies alike: the output folder
// (fresh, --overwrite or --resume; prepare_run_folder), the log (stderr and log.txt), SIGINT /
// SIGTERM turned into a checkpoint and a clean stop, and at each check point of the protocol
// the scheduled blow-up check and the checkpoint when one is due. The protocol says what its
// checkpoint holds (the `save` it passes) and what it writes at the end.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>

#include "granlift/domain.hpp"
#include "granlift/io/config.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/log.hpp"

namespace granlift {

class Simulation;

struct SessionOptions {
  bool resume = false;    // continue from the folder's checkpoint.h5
  bool overwrite = false; // replace a previous run's files
  bool echo = true;       // the log on stderr as well
  // The part of a decomposed box this process runs (on_parts.hpp), or none: only the lead part
  // prepares the folder and writes the log; the signals stop every part at the same step.
  const Domain *domain = nullptr;
};

class RunSession {
public:
  // Prepares the folder `out` for a run writing `files` and `dirs` (prepare_run_folder; log.txt
  // and checkpoint.h5 are added to `files`). The log is opened by open_log.
  RunSession(std::filesystem::path out, const SessionOptions &opt, const ChecksSection &checks,
             const CheckpointSection &checkpoint, std::initializer_list<const char *> files,
             std::initializer_list<const char *> dirs = {});

  const std::filesystem::path &out() const { return out_; }
  const std::filesystem::path &checkpoint_file() const { return checkpoint_file_; }
  bool resuming() const { return opt_.resume; }
  // Opens log.txt (appending when resuming): after the checkpoint has been read, so that a
  // refused resume leaves the folder as it was.
  study::StudyLog &open_log();
  // The log opened by open_log; std::logic_error before (a driver's bug, not the user's).
  study::StudyLog &log();
  // The blow-up checks' findings (a protocol that checkpoints them restores them here).
  HealthRecord &health() { return health_; }

  // The check points count from `step` (the state's, fresh or resumed); a resumed run's
  // scheduled checks fall on the steps of the run never stopped (check_due).
  void start_at(std::int64_t step);
  // The scheduled blow-up check, if one is due at the state's step (check_due).
  void check(const Simulation &sim);
  // At a check point of the protocol, at the state's step: the scheduled blow-up check (its
  // warning logged once); `save` (the protocol's checkpoint) when checkpoint.every steps have
  // passed or a signal came, guarded by a blow-up check that records nothing (so that when
  // checkpoints are written does not change the record) and logged with its size and time;
  // after a signal, Interrupted. Throws BlowUp.
  void check_point(const Simulation &sim, const std::function<void()> &save);
  // At the end: removes the checkpoint unless checkpoint.keep.
  void finish();

private:
  void checked(const Simulation &sim, bool scheduled);

  std::filesystem::path out_, checkpoint_file_;
  SessionOptions opt_;
  ChecksSection checks_;
  CheckpointSection checkpoint_;
  std::optional<study::StudyLog> log_;
  HealthRecord health_;
  SignalGuard signals_;
  std::int64_t last_checkpoint_ = 0, last_check_ = 0;
};

} // namespace granlift
