#pragma once
// What every long run shares (`granlift run`, generic or study): the output folder's rules
// (a previous run is replaced only with --overwrite, continued only with --resume), SIGINT /
// SIGTERM turned into a checkpoint and a clean stop, and the errors that end a run.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace granlift {

// A run stopped by SIGINT or SIGTERM, after writing its checkpoint (exit status 128 + signal).
struct Interrupted : std::runtime_error {
  int signal;
  explicit Interrupted(int sig)
      : std::runtime_error("interrupted by signal " + std::to_string(sig)), signal(sig) {}
};

// The state stopped being physics (Simulation::inspect: NaN, a grain through a wall, a grain
// faster than any contact can hold, an overlap above checks.max_overlap_d); the message holds
// the diagnostic. The last good checkpoint is kept (exit status 3).
struct BlowUp : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// While alive, SIGINT and SIGTERM are noted instead of ending the process (the handler resets
// itself: a second signal ends it at once). The run polls pending_signal() at its check points.
class SignalGuard {
public:
  SignalGuard();
  ~SignalGuard();
  SignalGuard(const SignalGuard &) = delete;
  SignalGuard &operator=(const SignalGuard &) = delete;

private:
  struct Saved;
  Saved *saved_;
};
int pending_signal(); // 0, SIGINT or SIGTERM

class Simulation;
struct ChecksSection;

// What the blow-up checks of a run have seen: the deepest contact and the fastest grain, and
// whether the overlap warning has been given (a study keeps it in its checkpoint, so that a
// resumed run warns and reports as if it had never stopped).
struct HealthRecord {
  double peak_overlap = 0;        // deepest contact seen, over the smaller diameter
  std::int64_t peak_step = -1;    // its step (-1: no check yet)
  std::string peak_contact;       // which grains (and body), where
  double max_speed = 0;           // fastest grain seen [m/s]
  std::int64_t max_speed_step = -1;
  bool warned_overlap = false;    // the log has said that a contact passed warn_overlap_d
};

// Throws BlowUp with Simulation::inspect's diagnostic when the state is no longer sound,
// naming `checkpoint` (the last good one) if it exists. With a `record`, adds the findings to
// it and returns, the first time a contact deeper than checks.warn_overlap_d is found, the
// warning for the log (step, depth, contact); the run goes on.
std::optional<std::string> check_sound(const Simulation &sim, const ChecksSection &checks,
                                       const std::filesystem::path &checkpoint,
                                       HealthRecord *record = nullptr);

// Whether a check point at `step` is due a scheduled blow-up check: the first check point in
// each window [k every, (k + 1) every) of steps, so that the checks fall on the same steps in a
// run resumed from a checkpoint written at `last_check` as in the run never stopped.
inline bool check_due(std::int64_t step, std::int64_t last_check, std::int64_t every) {
  return step / every > last_check / every;
}
const char *signal_name(int sig);

// The output folder of a run writing `files` and the folders `dirs`, with checkpoint.h5 among
// the files. Resuming: removes the temporary files that a kill during an atomic write left
// (io/atomic_file.hpp's ".NAME.tmp.PID.N"; those of `files`, and any in `dirs`; nothing else,
// nothing deeper), and requires checkpoint.h5.
// Otherwise: refuses a folder holding any of those files (InputError naming one and the
// options) unless `overwrite`, which removes them and the temporary files; creates the folder
// and checks that it is writable. Every refusal is an InputError.
void prepare_run_folder(const std::filesystem::path &out, bool resume, bool overwrite,
                        const std::vector<const char *> &files,
                        const std::vector<const char *> &dirs = {});

} // namespace granlift
