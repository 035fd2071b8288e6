#include "granlift/run_control.hpp"

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

namespace {
namespace fs = std::filesystem;
std::atomic<int> g_signal{0};
extern "C" void note_signal(int sig) { g_signal.store(sig); }
} // namespace

struct SignalGuard::Saved {
  struct sigaction old_int {
  }, old_term{};
};

SignalGuard::SignalGuard() : saved_(new Saved) {
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = note_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, &saved_->old_int);
  sigaction(SIGTERM, &sa, &saved_->old_term);
}

SignalGuard::~SignalGuard() {
  sigaction(SIGINT, &saved_->old_int, nullptr);
  sigaction(SIGTERM, &saved_->old_term, nullptr);
  delete saved_;
}

int pending_signal() { return g_signal.load(); }

std::optional<std::string> check_sound(const Simulation &sim, const ChecksSection &checks,
                                       const fs::path &checkpoint, HealthRecord *record) {
  const StateReport r = sim.inspect(checks.max_overlap_d);
  if (r.failure) {
    const double dt = sim.setup().dt, t_r = rayleigh_time(sim.setup().material);
    throw BlowUp(fmt::format("blow-up at {}; dt = {:g} s is {:.3g} of the Rayleigh time (at most "
                             "0.2 is stable); the last good checkpoint is {}",
                             *r.failure, dt, dt / t_r,
                             fs::exists(checkpoint) ? checkpoint.string()
                                                    : std::string("not written yet")));
  }
  if (!record) return std::nullopt;
  if (r.peak_overlap > record->peak_overlap)
    record->peak_overlap = r.peak_overlap, record->peak_step = r.step,
    record->peak_contact = r.peak_contact;
  if (r.max_speed > record->max_speed) record->max_speed = r.max_speed, record->max_speed_step = r.step;
  if (record->warned_overlap || r.peak_overlap <= checks.warn_overlap_d) return std::nullopt;
  record->warned_overlap = true;
  return fmt::format("step {}: a contact overlaps by {:.3g} of the smaller diameter {}, beyond "
                     "{:g} d (checks.warn_overlap_d), where the Hertz law leaves its small "
                     "strains; the run goes on, and stops only past {:g} d "
                     "(checks.max_overlap_d), where grains pass through each other (said once)",
                     r.step, r.peak_overlap, r.peak_contact, checks.warn_overlap_d,
                     checks.max_overlap_d);
}

const char *signal_name(int sig) {
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
}

namespace {

// The temporaries of the run's `files` in `out`, and any in the run's folders `dirs`.
void remove_run_temporaries(const fs::path &out, const std::vector<const char *> &files,
                            const std::vector<const char *> &dirs) {
  remove_temporaries(out, [&](const std::string &target) {
    return std::find(files.begin(), files.end(), target) != files.end();
  });
  for (const char *d : dirs)
    remove_temporaries(out / d, [](const std::string &) { return true; });
}

} // namespace

void prepare_run_folder(const fs::path &out, bool resume, bool overwrite,
                        const std::vector<const char *> &files,
                        const std::vector<const char *> &dirs) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InputError(fmt::format("output folder '{}' is a file", out.string()));
  if (resume) {
    remove_run_temporaries(out, files, dirs);
    if (!fs::exists(out / "checkpoint.h5", ec))
      throw InputError(fmt::format(
          "--resume: no checkpoint.h5 in '{}' to resume from{}", out.string(),
          fs::exists(out / "final_state.csv", ec) ? " (the run there has finished)" : ""));
    return;
  }
  std::vector<std::string> previous;
  for (const char *name : files)
    if (fs::exists(out / name, ec))
      previous.push_back(name);
  for (const char *name : dirs)
    if (fs::exists(out / name, ec))
      previous.push_back(std::string(name) + "/");
  if (!previous.empty() && !overwrite)
    throw InputError(fmt::format("output folder '{}' holds a previous run ({}); give --overwrite "
                                 "to replace it, --resume to continue it, or another --out",
                                 out.string(), previous.front()));
  for (const std::string &name : previous)
    fs::remove_all(out / name, ec);
  remove_run_temporaries(out, files, dirs);
  fs::create_directories(out, ec);
  if (ec)
    throw InputError(
        fmt::format("cannot create output folder '{}': {}", out.string(), ec.message()));
  // Writable? A read-only folder is an input error, found now rather than hours later.
  const fs::path probe = out / ".granlift-write-test";
  errno = 0;
  {
    std::ofstream f(probe);
    if (!f || !(f << "ok") || !f.flush()) {
      const std::string reason = errno != 0 ? std::strerror(errno) : "unknown reason";
      throw InputError(fmt::format("output folder '{}' is not writable: cannot create a file "
                                   "in it: {}",
                                   out.string(), reason));
    }
  }
  fs::remove(probe, ec);
}

} // namespace granlift
