#include "granlift/run_session.hpp"

#include <chrono>
#include <stdexcept>
#include <vector>

#include "granlift/on_parts.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

namespace fs = std::filesystem;

RunSession::RunSession(fs::path out, const SessionOptions &opt, const ChecksSection &checks,
                       const CheckpointSection &checkpoint,
                       std::initializer_list<const char *> files,
                       std::initializer_list<const char *> dirs)
    : out_(std::move(out)), checkpoint_file_(out_ / "checkpoint.h5"), opt_(opt), checks_(checks),
      checkpoint_(checkpoint) {
  std::vector<const char *> all(files);
  all.push_back("log.txt");
  all.push_back("checkpoint.h5");
  const std::vector<const char *> folders(dirs);
  lead_writes(opt.domain,
              [&] { prepare_run_folder(out_, opt.resume, opt.overwrite, all, folders); });
}

study::StudyLog &RunSession::open_log() {
  if (!is_lead(opt_.domain)) {  // the lead part's log says it all
    log_.emplace(fs::path{}, false);
    return *log_;
  }
  log_.emplace(out_ / "log.txt", opt_.echo);
  log_->set_progress_file(out_ / "progress.json");
  return *log_;
}

study::StudyLog &RunSession::log() {
  if (!log_)
    throw std::logic_error("RunSession::log() before open_log()");
  return *log_;
}

void RunSession::start_at(std::int64_t step) { last_checkpoint_ = last_check_ = step; }

void RunSession::checked(const Simulation &sim, bool scheduled) {
  if (const auto warning =
          check_sound(sim, checks_, checkpoint_file_, scheduled ? &health_ : nullptr))
    log().warn(*warning);
}

void RunSession::check(const Simulation &sim) {
  const std::int64_t step = sim.step_count();
  if (check_due(step, last_check_, checks_.every)) {
    checked(sim, true);
    last_check_ = step;
  }
}

void RunSession::check_point(const Simulation &sim, const std::function<void()> &save) {
  const std::int64_t step = sim.step_count();
  check(sim);
  const int sig = max_over_parts(opt_.domain, pending_signal());  // every part stops here
  if (sig != 0 || (checkpoint_.every > 0 && step - last_checkpoint_ >= checkpoint_.every)) {
    checked(sim, false);
    const auto t0 = std::chrono::steady_clock::now();
    save();
    if (is_lead(opt_.domain))
      log().print("checkpoint: step {} -> {} ({:.3g} MB, {:.2g} s)", step,
                  checkpoint_file_.filename().string(),
                  double(fs::file_size(checkpoint_file_)) / 1048576.0,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    last_checkpoint_ = step;
  }
  if (sig != 0) {
    log().print("stopped by {} at step {}; continue with: granlift run CONFIG --out {} --resume",
                signal_name(sig), step, out_.string());
    throw Interrupted(sig);
  }
}

void RunSession::finish() {
  if (checkpoint_.keep || !is_lead(opt_.domain))
    return;
  std::error_code ec;
  fs::remove(checkpoint_file_, ec);
}

} // namespace granlift
