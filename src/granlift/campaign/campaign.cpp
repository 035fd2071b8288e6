#include "granlift/campaign/campaign.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/log.hpp"
#include "granlift/study/progress_file.hpp"

namespace granlift::campaign {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {

std::string read_text(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string last_line(const fs::path &p) {
  std::string text = read_text(p);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  const std::size_t at = text.rfind('\n');
  return at == std::string::npos ? text : text.substr(at + 1);
}

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

CampaignIndex index_of(const CampaignConfig &cc) {
  CampaignIndex index;
  index.name = cc.name;
  index.campaign_file = cc.source.string();
  index.base = cc.base.string();
  index.varied_keys = cc.varied_keys;
  for (const CampaignCase &c : cc.cases) {
    CaseRecord r;
    r.name = c.name;
    r.values = c.values;
    r.estimate = estimate_case(c.config);
    index.cases.push_back(std::move(r));
  }
  return index;
}

// Holds an exclusive lock on DIR/.campaign.lock while alive.
class FolderLock {
public:
  explicit FolderLock(const fs::path &dir) {
    const fs::path file = dir / ".campaign.lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw InputError(fmt::format("cannot create '{}': {}", file.string(), std::strerror(errno)));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw InputError(fmt::format("another granlift campaign is running in '{}'", dir.string()));
    }
  }
  ~FolderLock() { ::close(fd_); }
  FolderLock(const FolderLock &) = delete;
  FolderLock &operator=(const FolderLock &) = delete;

private:
  int fd_ = -1;
};

// One case's `granlift run`, its output appended to the case's console.txt; the child dies
// with the campaign (PR_SET_PDEATHSIG), so a killed campaign leaves no case running.
pid_t start_case(const CampaignOptions &opt, const fs::path &folder, int threads) {
  std::vector<std::string> args = {opt.binary.string(), "run", (folder / "config.toml").string(),
                                   "--out", folder.string(), "--threads", std::to_string(threads)};
  if (fs::exists(folder / "checkpoint.h5"))
    args.push_back("--resume");
  else if (fs::exists(folder / "config.resolved.toml"))
    args.push_back("--overwrite"); // a run that stopped before its first checkpoint
  std::vector<char *> argv;
  for (std::string &a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string console = (folder / "console.txt").string();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(fmt::format("cannot start a case: {}", std::strerror(errno)));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int fd = ::open(console.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

int exit_code(int wait_status) {
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return WEXITSTATUS(wait_status);
}

void finish_case(const fs::path &dir, CaseRecord &c, int code) {
  c.exit_status = code;
  const fs::path folder = dir / c.folder();
  if (code == 0 && fs::exists(folder / "summary.json")) {
    c.status = CaseStatus::done;
    c.summary = nlohmann::json::parse(read_text(folder / "summary.json"));
    c.last_line.clear();
  } else if ((code == 128 + SIGINT || code == 128 + SIGTERM || code == 128 + SIGKILL) &&
             fs::exists(folder / "checkpoint.h5")) {
    c.status = CaseStatus::interrupted;
    c.last_line = last_line(folder / "console.txt");
  } else {
    c.status = CaseStatus::failed;
    c.last_line = last_line(folder / "console.txt");
  }
}

} // namespace

void read_case_folder(const fs::path &dir, CaseRecord &c) {
  const fs::path folder = dir / c.folder();
  if (fs::exists(folder / "summary.json")) {
    c.status = CaseStatus::done;
    c.exit_status = 0;
    c.last_line.clear();
    c.summary = nlohmann::json::parse(read_text(folder / "summary.json"));
  } else if (fs::exists(folder / "checkpoint.h5")) {
    c.status = CaseStatus::interrupted;
  } else if (std::ifstream f(folder / "exit_status"); f && (f >> c.exit_status) && c.exit_status != 0) {
    c.status = CaseStatus::failed;
    c.last_line = last_line(folder / "console.txt");
  } else if (c.status != CaseStatus::failed) {
    c.status = CaseStatus::pending;
  }
}

int available_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

Layout choose_layout(int cases, int cores, int jobs, int threads) {
  cases = std::max(cases, 1), cores = std::max(cores, 1);
  Layout l;
  if (jobs > 0 && threads > 0) return {jobs, threads};
  if (jobs > 0) return {jobs, std::max(1, cores / jobs)};
  if (threads > 0) return {std::max(1, std::min(cases, cores / threads)), threads};
  if (cases >= cores) return {cores, 1};
  return {cases, std::max(1, cores / cases)};
}

namespace {
// Whether a case folder's config.toml (written by this granlift or an earlier one) is `cfg`:
// the same text, or the same config as this version reads it (keys added since take their
// defaults; a file that no longer reads is not).
bool reads_as(const std::string &stored, const StudyConfig &cfg) {
  if (stored == to_toml(cfg)) return true;
  std::optional<StudyConfig> read = reread_study_config(stored);
  if (!read) return false;
  read->source = cfg.source;
  return to_toml(*read) == to_toml(cfg);
}
} // namespace

CampaignIndex prepare_campaign_folder(const CampaignConfig &cc, const fs::path &dir, bool resume,
                                      bool overwrite) {
  if (resume && overwrite) throw InputError("--resume and --overwrite exclude each other");
  const bool existing = fs::exists(dir / "campaign.json");
  if (existing && !resume && !overwrite)
    throw InputError(fmt::format("'{}' holds a campaign (campaign.json); give --resume to "
                                 "continue it, --overwrite to replace it, or another --out",
                                 dir.string()));
  if (resume && !existing)
    throw InputError(fmt::format("nothing to resume in '{}' (no campaign.json)", dir.string()));
  std::error_code ec;
  fs::create_directories(dir / "cases", ec);
  if (ec)
    throw InputError(fmt::format("cannot create '{}': {}", (dir / "cases").string(), ec.message()));
  CampaignIndex index = index_of(cc);
  if (resume) {
    // The campaign's cases must begin with the folder's, in order; cases added at the end (more
    // seeds, another ingredient) are new and run, the others resume.
    const CampaignIndex old = read_index(dir);
    for (std::size_t k = 0; k < old.cases.size(); ++k) {
      const std::string &a = old.cases[k].name;
      const std::string b = k < index.cases.size() ? index.cases[k].name : "(none)";
      if (a != b)
        throw InputError(fmt::format("--resume: the campaign's case {} is '{}', the one in '{}' "
                                     "is '{}'; resume with the campaign file of the run",
                                     k + 1, b, dir.string(), a));
      // What the folders cannot say: how each case's last run ended.
      index.cases[k].exit_status = old.cases[k].exit_status;
      index.cases[k].last_line = old.cases[k].last_line;
      if (old.cases[k].status == CaseStatus::failed) index.cases[k].status = CaseStatus::failed;
    }
  } else if (overwrite && existing) {
    fs::remove_all(dir / "cases");
    fs::remove_all(dir / "report");
    fs::remove(dir / "campaign.json");
    fs::remove(dir / "cases.csv");
    fs::create_directories(dir / "cases");
  }
  for (std::size_t k = 0; k < cc.cases.size(); ++k) {
    const fs::path folder = dir / index.cases[k].folder();
    const std::string text = to_toml(cc.cases[k].config);
    if (resume && fs::exists(folder / "config.toml")) {
      if (!reads_as(read_text(folder / "config.toml"), cc.cases[k].config))
        throw InputError(fmt::format("--resume: case '{}' has another config in '{}' than the "
                                     "campaign gives it; resume with the campaign file of the run",
                                     index.cases[k].name, (folder / "config.toml").string()));
    } else {
      fs::create_directories(folder);
      write_file_atomic(folder / "config.toml", text);
    }
    read_case_folder(dir, index.cases[k]);
  }
  write_index(dir, index);
  return index;
}

namespace {

// The cases of a campaign running here: at most layout.jobs `granlift run` processes at once,
// the index rewritten as each starts and ends, a progress line every progress_every_s.
class CasePool {
public:
  CasePool(const fs::path &dir, CampaignIndex &index, const CampaignOptions &opt, Layout layout,
           double rate)
      : dir_(dir), index_(index), opt_(opt), layout_(layout), rate_(rate) {}

  // Runs the cases `todo` (indices into the index); throws Interrupted after a signal, once
  // the running cases have stopped (each writes its checkpoint).
  void run(const std::vector<std::size_t> &todo) {
    std::size_t next = 0;
    while (true) {
      while (running_.size() < std::size_t(layout_.jobs) && next < todo.size() && !pending_signal())
        start(todo[next++]);
      if (running_.empty())
        break;
      int st = 0;
      if (const pid_t pid = ::waitpid(-1, &st, WNOHANG); pid > 0) {
        reap(pid, st);
        continue;
      }
      if (const int sig = pending_signal())
        stop(sig);
      progress(false);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    progress(true);
  }

private:
  struct Running {
    pid_t pid;
    std::size_t k;
    clock_type::time_point start;
    double start_ps = -1;  // the case's progress when first read (a resumed case's earlier runs)
  };

  void start(std::size_t k) {
    index_.cases[k].status = CaseStatus::running;
    running_.push_back(
        {start_case(opt_, dir_ / index_.cases[k].folder(), layout_.threads), k, clock_type::now()});
    write_index(dir_, index_);
  }

  void reap(pid_t pid, int wait_status) {
    const auto it = std::find_if(running_.begin(), running_.end(),
                                 [&](const Running &r) { return r.pid == pid; });
    if (it == running_.end())
      return;
    CaseRecord &c = index_.cases[it->k];
    finish_case(dir_, c, exit_code(wait_status));
    if (c.status == CaseStatus::done)
      ps_this_session_ += c.estimate.particle_steps() - std::max(0.0, it->start_ps);
    if (opt_.echo)
      fmt::print(stderr, "campaign: case {} {} (exit status {}){}\n", c.name, status_name(c.status),
                 c.exit_status, c.last_line.empty() ? "" : ": " + c.last_line);
    running_.erase(it);
    write_index(dir_, index_);
  }

  // The running cases asked to stop (SIGTERM: each checkpoints) and waited for.
  [[noreturn]] void stop(int sig) {
    for (const Running &r : running_)
      ::kill(r.pid, SIGTERM);
    while (!running_.empty()) {
      int st = 0;
      const pid_t pid = ::waitpid(-1, &st, 0);
      if (pid < 0)
        break;
      reap(pid, st);
    }
    write_index(dir_, index_);
    throw Interrupted(sig);
  }

  // Particle-steps of running case `r` done so far (its first reading kept as its start).
  double progress_of(Running &r) {
    const CaseRecord &c = index_.cases[r.k];
    const double ps = progress_particle_steps(
        c.estimate, study::read_progress(dir_ / c.folder() / "progress.json"),
        seconds_since(r.start) * rate_);
    if (r.start_ps < 0)
      r.start_ps = ps;
    return ps;
  }

  // "campaign: D done, R running, L left; P particle-steps done, elapsed E, about T left", the
  // time left from the particle-steps left at the rate of the last kRateWindowS (the engine's
  // bench rate until there is one).
  void progress(bool force) {
    if (!opt_.echo || (!force && seconds_since(last_print_) < opt_.progress_every_s))
      return;
    last_print_ = clock_type::now();
    double running_ps = 0, session_ps = ps_this_session_;
    for (Running &r : running_) {
      const double ps = progress_of(r);
      running_ps += ps;
      session_ps += ps - r.start_ps;
    }
    std::map<CaseStatus, int> n;
    double done_ps = 0, open_ps = 0;
    for (const CaseRecord &c : index_.cases) {
      ++n[c.status];
      (c.status == CaseStatus::done ? done_ps : open_ps) +=
          c.status == CaseStatus::failed ? 0.0 : c.estimate.particle_steps();
    }
    const double left = std::max(0.0, open_ps - running_ps);
    const double elapsed = seconds_since(t0_);
    recent_.add(elapsed, session_ps);
    const double aggregate = recent_.rate().value_or(rate_ * double(layout_.jobs));
    fmt::print(stderr,
               "campaign: {} done, {} running, {} left{}; {:.3g} particle-steps done, "
               "elapsed {}, about {} left\n",
               n[CaseStatus::done], running_.size(),
               index_.cases.size() - std::size_t(n[CaseStatus::done]) - running_.size(),
               n[CaseStatus::failed] ? fmt::format(" ({} failed)", n[CaseStatus::failed]) : "",
               done_ps + running_ps, study::format_duration(elapsed),
               study::format_duration(left / std::max(aggregate, 1.0)));
  }

  const fs::path &dir_;
  CampaignIndex &index_;
  const CampaignOptions &opt_;
  const Layout layout_;
  const double rate_;
  static constexpr double kRateWindowS = 1200;  // long against the progress lines, short against a campaign
  double ps_this_session_ = 0;  // of the cases done in this session, counted from their start
  RecentRate recent_{kRateWindowS};
  std::vector<Running> running_;
  const clock_type::time_point t0_ = clock_type::now();
  clock_type::time_point last_print_ = t0_;
};

} // namespace

int run_campaign(const CampaignConfig &cc, const fs::path &dir, const CampaignOptions &opt) {
  fs::create_directories(dir);
  FolderLock lock(dir);
  CampaignIndex index = prepare_campaign_folder(cc, dir, opt.resume, opt.overwrite);
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < index.cases.size(); ++k)
    if (index.cases[k].status != CaseStatus::done) todo.push_back(k);
  const Layout layout = choose_layout(int(todo.size()), available_cores(), opt.jobs, opt.threads);
  const double rate = todo.empty() ? 0.0 : measured_rate(layout.threads);
  if (opt.echo)
    fmt::print(stderr,
               "campaign {}: {} cases, {} to run, {} at once with {} thread{} each "
               "(engine here: {:.3g} particle-steps/s per case); into {}\n",
               cc.name, index.cases.size(), todo.size(), layout.jobs, layout.threads,
               layout.threads == 1 ? "" : "s", rate, dir.string());
  SignalGuard signals;
  try {
    CasePool(dir, index, opt, layout, rate).run(todo);
  } catch (const Interrupted &stop) {
    if (opt.echo)
      fmt::print(stderr,
                 "campaign: stopped by {}; continue with: granlift campaign {} --out {} "
                 "--resume\n",
                 signal_name(stop.signal), cc.source.string(), dir.string());
    throw;
  }
  write_index(dir, index);
  const bool all_done = std::all_of(index.cases.begin(), index.cases.end(),
                                    [](const CaseRecord &c) { return c.status == CaseStatus::done; });
  if (opt.echo) fmt::print(stderr, "{}", status_table(index));
  return all_done ? 0 : 1;
}

void print_dry_run(const CampaignConfig &cc, const CampaignOptions &opt) {
  const CampaignIndex index = index_of(cc);
  const Layout layout =
      choose_layout(int(index.cases.size()), available_cores(), opt.jobs, opt.threads);
  const double rate = measured_rate(layout.threads);
  fmt::print("campaign {}: {} cases from {}\n", cc.name, index.cases.size(), cc.base.string());
  fmt::print("{:<44} {:>10} {:>12} {:>12} {:>10}\n", "case", "grains", "steps", "part.-steps",
             "time here");
  double total = 0;
  for (const CaseRecord &c : index.cases) {
    const CaseEstimate &e = c.estimate;
    total += e.particle_steps();
    fmt::print("{:<44} {:>10.0f} {:>12.0f} {:>12.3g} {:>10}\n", c.name, e.particles,
               e.prepare_steps + e.drive_steps, e.particle_steps(),
               study::format_duration(e.particle_steps() / rate));
  }
  const double jobs = std::min<double>(layout.jobs, double(index.cases.size()));
  fmt::print("total {:.3g} particle-steps; here {} at once with {} thread{} each ({:.3g} "
             "particle-steps/s per case, measured on the bench bed): about {}\n",
             total, layout.jobs, layout.threads, layout.threads == 1 ? "" : "s", rate,
             study::format_duration(total / (rate * jobs)));
  fmt::print("(a lower bound: study cases run 1.5-2.3 times slower per particle-step than the "
             "bench bed here; see the README)\n");
}

} // namespace granlift::campaign
