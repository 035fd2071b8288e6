#pragma once
// What every long run shares (`granlift run`, generic or study): the output folder's rules
// (a previous run is replaced only with --overwrite, continued only with --resume), SIGINT /
// SIGTERM turned into a checkpoint and a clean stop, and the errors that end a run.
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace granlift {

// A run stopped by SIGINT or SIGTERM, after writing its checkpoint (exit status 128 + signal).
struct Interrupted : std::runtime_error {
  int signal;
  explicit Interrupted(int sig)
      : std::runtime_error("interrupted by signal " + std::to_string(sig)), signal(sig) {}
};

// The state stopped being physics (Simulation::find_blow_up: NaN, a grain through a wall, an
// overlap above checks.max_overlap_d); the message holds the diagnostic. The last good
// checkpoint is kept (exit status 3).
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
// Throws BlowUp with Simulation::find_blow_up's diagnostic when the state is no longer sound,
// naming `checkpoint` (the last good one) if it exists.
void check_sound(const Simulation &sim, double max_overlap_d,
                 const std::filesystem::path &checkpoint);
const char *signal_name(int sig);

// The output folder of a run writing `files` and the folders `dirs`, with checkpoint.h5 among
// the files. Resuming: removes the temporary files that a kill during an atomic write left
// (io::write_bytes_atomic's ".NAME.tmp.PID.N", h5::write_atomic's "NAME.tmpPID"; those of
// `files`, and any in `dirs`; nothing else, nothing deeper), and requires checkpoint.h5.
// Otherwise: refuses a folder holding any of those files (InputError naming one and the
// options) unless `overwrite`, which removes them and the temporary files; creates the folder
// and checks that it is writable. Every refusal is an InputError.
void prepare_run_folder(const std::filesystem::path &out, bool resume, bool overwrite,
                        std::initializer_list<const char *> files,
                        std::initializer_list<const char *> dirs = {});

} // namespace granlift
