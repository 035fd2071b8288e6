// granlift: command-line entry point (README). Parses the command line and hands each
// subcommand to its module: run (generic, or the lift study for a config with a [study]
// section), check, bench, bench-bed, campaign, report, keys.
#include <omp.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <filesystem>
#include <fmt/format.h>
#include <stdexcept>
#include <string>
#include <vector>

#include "granlift/campaign/campaign.hpp"
#include "granlift/campaign/slurm.hpp"
#include "granlift/core/material.hpp"
#include "granlift/generic_run.hpp"
#include "granlift/io/campaign_config.hpp"
#include "granlift/io/config.hpp"
#include "granlift/io/config_keys.hpp"
#include "granlift/study/summary.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/study_config.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/perf/bench_command.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/runner.hpp"
#ifdef GRANLIFT_WITH_MPI
#include "granlift/parallel/bench_ranks.hpp"
#include "granlift/parallel/launch.hpp"
#endif

namespace fs = std::filesystem;
using namespace granlift;

namespace {

constexpr int kExitInput = 2;
constexpr int kExitBlowUp = 3;
constexpr int kExitOutput = 4;

// With several threads, pin thread k to the k-th CPU the process may use (as OMP_PROC_BIND=true
// would): each thread then keeps the grains of its static share in its own cache instead of
// migrating between cores (about +15 % on two threads on the project machine). Left to the
// OpenMP runtime when the user sets OMP_PROC_BIND or OMP_PLACES, or when there are more
// threads than CPUs.
void bind_threads() {
  if (std::getenv("OMP_PROC_BIND") || std::getenv("OMP_PLACES") || std::getenv("GOMP_CPU_AFFINITY"))
    return;
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return;
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  const int threads = omp_get_max_threads();
  if (threads < 2 || threads > int(cpus.size())) return;
#pragma omp parallel num_threads(threads)
  {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpus[std::size_t(omp_get_thread_num())], &one);
    sched_setaffinity(0, sizeof one, &one);  // 0: the calling thread
  }
}

// `bind`: pin the threads (not for a campaign, whose cases inherit its CPUs and pin their own).
void set_threads(int threads, bool bind) {
  if (threads > 0) omp_set_num_threads(threads);
  if (bind) bind_threads();
}

// `domain`: this rank's part of the box under mpirun, else none.
int cmd_run(const std::string &config_path, const std::string &out_dir,
            const std::vector<std::string> &overrides, bool resume, bool overwrite,
            Domain *domain = nullptr) {
  // A [study] section makes it the lift study of physics.md §3-4 (study/runner.hpp).
  if (is_study_config(config_path, overrides)) {
    study::StudyRunOptions opt;
    opt.plot_script = fs::path(GRANLIFT_SOURCE_DIR) / "analysis" / "plot_run.py";
    opt.resume = resume;
    opt.overwrite = overwrite;
    opt.domain = domain;
    return study::run_study_command(config_path, out_dir, overrides, opt);
  }
  GenericRunOptions opt;
  opt.resume = resume;
  opt.overwrite = overwrite;
  opt.domain = domain;
  run_generic(load_run_config(config_path, overrides), out_dir.empty() ? fs::path("out") : fs::path(out_dir), opt);
  return 0;
}

void print_coefficients(const char *name, const ContactCoefficients &c, bool linear) {
  fmt::print("  {}\n", name);
  if (linear) {
    fmt::print("    kn   = {:.6g} N m^-1\n", c.kn_star);
    fmt::print("    kt   = {:.6g} N m^-1\n", c.kt_star);
    fmt::print("    gn   = {:.6g} kg s^-1\n", c.gn_star);
    fmt::print("    gt   = {:.6g} kg s^-1\n", c.gt_star);
    return;
  }
  fmt::print("    k*n  = {:.6g} N m^-3/2\n", c.kn_star);
  fmt::print("    k*t  = {:.6g} N m^-3/2\n", c.kt_star);
  fmt::print("    g*n  = {:.6g} kg s^-1 m^-1/4\n", c.gn_star);
  fmt::print("    g*t  = {:.6g} kg s^-1 m^-1/4\n", c.gt_star);
}

// The rolling resistance's coefficients (none without material.rolling_friction).
void print_rolling(const char *name, const ContactCoefficients &c, bool linear) {
  if (linear)
    fmt::print("  {}: kr = {:.6g} N m^-1, gr = {:.6g} kg s^-1, mu_r = {:g}\n", name, c.kr_star,
               c.gr_star, c.mu_r);
  else
    fmt::print("  {}: k*r = {:.6g} N m^-3/2, g*r = {:.6g} kg s^-1 m^-1/4, mu_r = {:g}\n", name,
               c.kr_star, c.gr_star, c.mu_r);
}

int cmd_check(const std::string &config_path, const std::vector<std::string> &overrides) {
  Material mat;
  double dt = 1e-5;
  if (!config_path.empty() && is_study_config(config_path, overrides)) {
    const StudyConfig cfg = load_study_config(config_path, overrides);
    mat = cfg.material;
    dt = cfg.time.dt;
  } else if (!config_path.empty()) {
    const RunConfig cfg = load_run_config(config_path, overrides);
    mat = cfg.material;
    dt = cfg.time.dt;
  }
  const TableI t = table_one(mat);
  fmt::print("material: d = {:g} m, rho_g = {:g} kg/m^3, E = {:g} Pa, nu = {:g}, e = {:g}, "
             "mu_g = {:g}\n",
             mat.diameter, mat.density, mat.young, mat.poisson, mat.restitution, mat.friction);
  const bool linear = mat.law == ContactLaw::linear;
  if (linear)
    fmt::print("linear spring-dashpot law, contact time t_c = {:g} s (dt / t_c = {:.4g}):\n",
               mat.contact_time, dt / mat.contact_time);
  else
    fmt::print("Table I (paper Appendix A), derived:\n");
  print_coefficients("grain-grain", t.grain_grain, linear);
  print_coefficients("grain-wall (sphere-plane, also the cylinder)", t.grain_wall, linear);
  if (mat.rolling_friction > 0) {
    fmt::print("rolling resistance (kr = 2.25 mu_r^2 kn, dashpot {:g} of critical):\n",
               mat.rolling_damping);
    print_rolling("grain-grain", t.grain_grain, linear);
    print_rolling("grain-wall", t.grain_wall, linear);
  }
  fmt::print("beta             = {:.6g}\n", t.beta);
  fmt::print("grain mass m     = {:.6g} kg\n", t.grain_mass);
  fmt::print("Rayleigh time    = {:.6g} s\n", t.rayleigh_time);
  fmt::print("dt               = {:g} s\n", dt);
  fmt::print("dt / T_Rayleigh  = {:.4g}\n", dt / t.rayleigh_time);
  return 0;
}

// `granlift campaign FILE --out DIR`: the cases run here (or listed, with --dry-run).
int cmd_campaign(const std::string &file, const std::string &out, bool dry_run, int threads,
                 campaign::CampaignOptions opt) {
  if (file.empty()) throw InputError("campaign: give the campaign file (or: campaign status DIR)");
  const CampaignConfig cc = load_campaign(file);
  opt.threads = threads;
  opt.binary = fs::read_symlink("/proc/self/exe");
  if (dry_run) {
    campaign::print_dry_run(cc, opt);
    return 0;
  }
  if (out.empty()) throw InputError("campaign: give the campaign folder with --out DIR");
  return campaign::run_campaign(cc, out, opt);
}

// `granlift report DIR`: analysis/report.py draws the campaign's figures and pages.
int cmd_report(const std::string &dir) {
  const fs::path script = fs::path(GRANLIFT_SOURCE_DIR) / "analysis" / "report.py";
  if (!fs::exists(script)) throw std::runtime_error("the report script " + script.string() + " is missing");
  std::string python = "/usr/bin/python3", path = script.string(), folder = dir;
  char *argv[] = {python.data(), path.data(), folder.data(), nullptr};
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot run " + path);
  if (pid == 0) {
    execv(argv[0], argv);
    _exit(127);
  }
  int st = 0;
  if (waitpid(pid, &st, 0) < 0 || !WIFEXITED(st)) throw std::runtime_error("cannot run " + path);
  if (WEXITSTATUS(st) == 127) throw std::runtime_error("cannot run /usr/bin/python3 " + path);
  return WEXITSTATUS(st);
}

// The options of each subcommand, filled by CLI11.
struct RunArgs {
  std::string config, out;
  std::vector<std::string> overrides;
  bool resume = false, overwrite = false;
};

struct CheckArgs {
  std::string config;
  std::vector<std::string> overrides;
};

struct CampaignArgs {
  std::string file, out, emit, dir; // dir: of campaign status and campaign collect
  bool dry_run = false;
  campaign::CampaignOptions opt;
  campaign::SlurmOptions slurm;
  CLI::App *status = nullptr, *collect = nullptr;
};

struct BenchBedArgs {
  std::uint64_t seed = kBenchBedSeed;
  std::string out;
  bool remake = false;
  double size_std = 0;
};

// `--threads` on `on`: 0 (or none given): OMP_NUM_THREADS, else all cores.
void add_threads_option(CLI::App *on, int &threads) {
  on->add_option("--threads", threads,
                 "OpenMP threads (0 or none: OMP_NUM_THREADS, else all cores)")
      ->check(CLI::Range(0, 1024));
}

CLI::App *add_run_command(CLI::App &app, RunArgs &a, int &threads) {
  auto *run = app.add_subcommand("run", "run a simulation from a TOML config");
  run->add_option("config", a.config, "config file (TOML)")->required();
  run->add_option("--out", a.out, "output folder (default: out)");
  run->add_option("--set", a.overrides, "override a key: section.key=value (repeatable)");
  add_threads_option(run, threads);
  run->add_flag("--resume", a.resume, "continue the run in --out from its checkpoint.h5");
  run->add_flag("--overwrite", a.overwrite, "replace a previous run's files in --out");
  return run;
}

CLI::App *add_check_command(CLI::App &app, CheckArgs &a) {
  auto *check = app.add_subcommand("check", "print the derived contact coefficients (Table I)");
  check->add_option("config", a.config, "config file (default: default material)");
  check->add_option("--set", a.overrides, "override a key: section.key=value (repeatable)");
  return check;
}

CLI::App *add_bench_command(CLI::App &app, BenchOptions &o, int &threads) {
  auto *bench = app.add_subcommand(
      "bench", "the standard sheared-bed benchmark (the bench bed, 15,960 grains)");
  bench->add_option("--steps", o.steps, "steps to run")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 50));
  add_threads_option(bench, threads);
  auto *state = bench->add_option("--state", o.state,
                                  "state CSV (default: the bench bed, granlift bench-bed)");
  bench->add_flag("--record", o.record, "append the result as JSON to bench/results.jsonl");
  bench->add_flag("--profile", o.profile, "print the time spent in each stage");
  bench->add_option("--rolling-friction", o.rolling_friction,
                    "the grains' rolling resistance mu_r (what it costs; default 0: none)")
      ->check(CLI::Range(0.0, 1.0));
  bench->add_option("--size-std", o.size_std,
                    "the bench bed of several sizes: a normal of this relative spread cut at 2 s "
                    "(the experiment's beads: 0.0566), made by granlift bench-bed --size-std")
      ->check(CLI::Range(0.0, 0.2))
      ->excludes(state);
  bench->add_option("--tiles-x", o.tiles_x, "copies of the bed along x (weak scaling)")
      ->check(CLI::Range(1, 256));
  bench->add_option(
      "--final-state", o.final_state,
      "write the state after the last step to this CSV (the regression fingerprints)");
  auto *scale_flag = bench->add_flag(
      "--scale", o.scale,
      "run the bed tiled and cut from ~2,000 to ~200,000 grains; each size runs at least --steps "
      "steps and as many particle-steps as the whole bed in --steps");
  bench
      ->add_option("--rounds", o.rounds,
                   "with --scale: run every size this many times, the sizes in turn, and "
                   "report each size's median, and each round's ratio")
      ->check(CLI::Range(1, 1000))
      ->needs(scale_flag);
  return bench;
}

// `campaign --emit slurm` and the options of the scripts it writes.
void add_slurm_options(CLI::App *campaign, CampaignArgs &a) {
  campaign::SlurmOptions &slurm = a.slurm;
  campaign
      ->add_option("--emit", a.emit,
                   "write the case folders and scripts for a cluster, run nothing")
      ->check(CLI::IsMember({"slurm"}));
  campaign->add_option("--partition", slurm.partition, "with --emit slurm: the partition");
  campaign->add_option("--account", slurm.account, "with --emit slurm: the account");
  campaign->add_option("--time", slurm.time,
                       "with --emit slurm: each task's time limit (HH:MM:SS)");
  campaign->add_option("--mem", slurm.mem, "with --emit slurm: memory per task (e.g. 4G)");
  campaign->add_option("--cpus-per-task", slurm.cpus_per_task,
                       "with --emit slurm: threads of each case (default 1)");
  campaign->add_option("--ntasks", slurm.ntasks,
                       "with --emit slurm: MPI ranks of each case (srun; default 1)");
  campaign->add_option("--throttle", slurm.throttle,
                       "with --emit slurm: array tasks at once (default: no limit)");
  campaign->add_option("--warn-seconds", slurm.warn_seconds,
                       "with --emit slurm: seconds before the time limit at which a case "
                       "checkpoints and its task requeues itself (default 300)");
  campaign->add_option("--granlift", slurm.binary,
                       "with --emit slurm: the granlift binary on the cluster (default: granlift "
                       "on PATH; $GRANLIFT in the job overrides it)");
}

CLI::App *add_campaign_command(CLI::App &app, CampaignArgs &a, int &threads) {
  auto *campaign = app.add_subcommand(
      "campaign", "run a campaign of study cases (CAMPAIGN.toml), or show one (campaign status)");
  campaign->add_option("campaign", a.file, "campaign file (TOML)");
  campaign->add_option("--out", a.out, "campaign folder (cases/, campaign.json, cases.csv)");
  campaign->add_option("--jobs", a.opt.jobs, "cases at once (default: fill the cores)")
      ->check(CLI::Range(1, 4096));
  add_threads_option(campaign, threads);
  campaign->add_flag("--resume", a.opt.resume,
                     "continue the campaign in --out: done cases are kept, the others resumed");
  campaign->add_flag("--overwrite", a.opt.overwrite, "replace a campaign in --out");
  campaign->add_flag("--dry-run", a.dry_run,
                     "list the cases with their grains, particle-steps and time here; run nothing");
  add_slurm_options(campaign, a);
  a.status = campaign->add_subcommand("status", "print a campaign's index");
  a.status->add_option("dir", a.dir, "campaign folder")->required();
  a.collect = campaign->add_subcommand(
      "collect", "rebuild a campaign's index from its case folders (after a cluster run)");
  a.collect->add_option("dir", a.dir, "campaign folder")->required();
  return campaign;
}

CLI::App *add_report_command(CLI::App &app, std::string &dir) {
  auto *report = app.add_subcommand("report", "draw a campaign's report (figures, index.html)");
  report->add_option("dir", dir, "campaign folder")->required();
  return report;
}

CLI::App *add_keys_command(CLI::App &app, std::string &which) {
  auto *keys = app.add_subcommand(
      "keys", "list every config key (meaning, unit, default) or summary.json key (Markdown)");
  keys->add_option("which", which, "run (generic config), study, campaign, or summary (summary.json)")
      ->required()
      ->check(CLI::IsMember({"run", "study", "campaign", "summary"}));
  return keys;
}

CLI::App *add_bench_bed_command(CLI::App &app, BenchBedArgs &a, int &threads) {
  auto *bench_bed = app.add_subcommand(
      "bench-bed", "make (once, then cached in the build folder) the benchmark's settled bed");
  bench_bed->add_option("--seed", a.seed, "pouring seed (the benchmark's: 1)");
  bench_bed->add_option("--out", a.out, "also write the bed to this CSV file");
  bench_bed->add_option("--size-std", a.size_std,
                        "grains of several sizes: a normal of this relative spread cut at 2 s "
                        "(the experiment's beads: 0.0566; default 0: one size)")
      ->check(CLI::Range(0.0, 0.2));
  bench_bed->add_flag("--remake", a.remake,
                      "make the bed anew and replace the cached one (the test suite does)");
  add_threads_option(bench_bed, threads);
  return bench_bed;
}

// `granlift campaign ...`: status, collect, --emit slurm, or the campaign run here.
int campaign_command(const CampaignArgs &a, int threads) {
  if (*a.status) {
    fmt::print("{}", campaign::status_table(campaign::read_index(a.dir)));
    return 0;
  }
  if (*a.collect) {
    const campaign::CampaignIndex index = campaign::collect_index(a.dir);
    fmt::print("{}", campaign::status_table(index));
    return std::all_of(index.cases.begin(), index.cases.end(),
                       [](const auto &c) { return c.status == campaign::CaseStatus::done; })
               ? 0
               : 1;
  }
  if (!a.emit.empty()) {
    if (a.file.empty() || a.out.empty())
      throw InputError("campaign --emit slurm: give the campaign file and --out DIR");
    campaign::emit_slurm(load_campaign(a.file), a.out, a.slurm, a.opt.resume, a.opt.overwrite);
    fmt::print("wrote {0}/slurm/array.sbatch, collect.sbatch and submit.sh; submit with: "
               "{0}/slurm/submit.sh\n",
               a.out);
    return 0;
  }
  return cmd_campaign(a.file, a.out, a.dry_run, threads, a.opt);
}

// Runs `command`, turning what it throws into a message on stderr and the exit status of its
// kind (README): 128 + signal, 3 blow-up, 2 bad input, 4 output not written, 1 otherwise.
// `rank`: under mpirun this process's rank; the errors that every rank meets alike (the same
// input, collective checks and writes: on_parts.hpp) are said by rank 0 only. `alike`: set
// to whether the error is one of those (every rank stops with it).
template <class Command> int with_exit_status(const Command &command, int rank, bool &alike) {
  alike = true;
  const auto say = [&](bool every_rank_alike, const char *what, const char *text) {
    alike = every_rank_alike;
    if (rank == 0)
      std::fprintf(stderr, "granlift: %s%s\n", what, text);
    else if (!every_rank_alike)
      std::fprintf(stderr, "granlift (rank %d): %s%s\n", rank, what, text);
  };
  try {
    return command();
  } catch (const Interrupted &e) {
    say(true, "", fmt::format("stopped by signal {}; checkpoint written, continue with --resume",
                              e.signal).c_str());
    return 128 + e.signal;
  } catch (const BlowUp &e) {
    say(true, "", e.what());
    return kExitBlowUp;
  } catch (const InputError &e) {
    say(true, "error: ", e.what());
    return kExitInput;
  } catch (const OutputError &e) {
    say(true, "error: ", e.what());
    return kExitOutput;
  } catch (const std::invalid_argument &e) {
    say(false, "error: ", e.what());
    return kExitInput;
  } catch (const std::exception &e) {
    say(false, "failed: ", e.what());
    return 1;
  }
}

} // namespace

// An MPI session when an MPI launcher started this process with several ranks; else none.
std::shared_ptr<void> start_ranks([[maybe_unused]] int &argc, [[maybe_unused]] char **&argv) {
#ifdef GRANLIFT_WITH_MPI
  if (parallel::launched_on_ranks())
    return std::make_shared<parallel::MpiSession>(argc, argv);
#endif
  return nullptr;
}

// This process's MPI rank when on several ranks, else 0.
int rank_of([[maybe_unused]] bool on_ranks) {
#ifdef GRANLIFT_WITH_MPI
  if (on_ranks)
    return parallel::world_rank();
#endif
  return 0;
}

int main(int argc, char **argv) {
  const std::shared_ptr<void> mpi = start_ranks(argc, argv);
  const bool on_ranks = mpi != nullptr;
  CLI::App app{"granlift: DEM engine and study workflow for forces on objects in granular media"};
  app.require_subcommand(1);
  int threads = 0;
  add_threads_option(&app, threads);
  RunArgs run_args;
  CheckArgs check_args;
  BenchOptions bench_opt;
  CampaignArgs campaign_args;
  std::string report_dir;
  BenchBedArgs bed_args;
  std::string keys_of;
  const CLI::App *run = add_run_command(app, run_args, threads);
  const CLI::App *check = add_check_command(app, check_args);
  const CLI::App *bench = add_bench_command(app, bench_opt, threads);
  const CLI::App *campaign = add_campaign_command(app, campaign_args, threads);
  const CLI::App *report = add_report_command(app, report_dir);
  const CLI::App *bench_bed = add_bench_bed_command(app, bed_args, threads);
  const CLI::App *keys = add_keys_command(app, keys_of);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    return app.exit(e) == 0 ? 0 : kExitInput;
  }
  set_threads(threads, !*campaign);
  bool alike = true;
  const int status = with_exit_status([&] {
    if (*run && run_args.resume && run_args.overwrite)
      throw InputError("--resume and --overwrite exclude each other");
    if (on_ranks) {
#ifdef GRANLIFT_WITH_MPI
      if (*bench)
        return parallel::bench_on_ranks(bench_opt);
      if (*run)
        return parallel::with_slab_domain([&](Domain &d) {
          const RunArgs &a = run_args;
          return cmd_run(a.config, a.out, a.overrides, a.resume, a.overwrite, &d);
        });
#endif
      throw InputError("on several MPI ranks only `granlift run` and `granlift bench` run "
                       "(docs/mpi.md); start the other commands without mpirun");
    }
    if (*run) {
      const RunArgs &a = run_args;
      return cmd_run(a.config, a.out, a.overrides, a.resume, a.overwrite);
    }
    if (*check)
      return cmd_check(check_args.config, check_args.overrides);
    if (*bench)
      return bench_command(bench_opt, fs::path(GRANLIFT_SOURCE_DIR) / "bench" / "results.jsonl");
    if (*bench_bed)
      return bench_bed_command(bed_args.seed, bed_args.out, bed_args.remake, bed_args.size_std);
    if (*campaign)
      return campaign_command(campaign_args, threads);
    if (*report)
      return cmd_report(report_dir);
    if (*keys) {
      fmt::print("{}", keys_of == "summary"    ? study::summary_keys_markdown()
                       : keys_of == "campaign" ? keys_markdown(campaign_config_keys())
                       : keys_of == "run"      ? keys_markdown(run_config_keys())
                                               : keys_markdown(study_config_keys()));
      return 0;
    }
    return 0;
  }, rank_of(on_ranks), alike);
#ifdef GRANLIFT_WITH_MPI
  // A rank that stops on its own may leave others waiting for it in a collective: end them all.
  if (on_ranks && status != 0 && !alike)
    parallel::abort_ranks(status);
#endif
  return status;
}
