// granlift: command-line entry point (README). Subcommands: run (generic, or the lift study
// for a config with a [study] section), check, bench.
#include <omp.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "granlift/campaign/campaign.hpp"
#include "granlift/campaign/slurm.hpp"
#include "granlift/core/material.hpp"
#include "granlift/generic_run.hpp"
#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/series.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/simulation.hpp"
#include "granlift/study/runner.hpp"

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

int cmd_run(const std::string &config_path, const std::string &out_dir,
            const std::vector<std::string> &overrides, bool resume, bool overwrite) {
  // A [study] section makes it the lift study of physics.md §3-4 (study/runner.hpp).
  if (is_study_config(config_path, overrides)) {
    study::StudyRunOptions opt;
    opt.plot_script = fs::path(GRANLIFT_SOURCE_DIR) / "analysis" / "plot_run.py";
    opt.resume = resume;
    opt.overwrite = overwrite;
    return study::run_study_command(config_path, out_dir, overrides, opt);
  }
  GenericRunOptions opt;
  opt.resume = resume;
  opt.overwrite = overwrite;
  run_generic(load_run_config(config_path, overrides), out_dir.empty() ? fs::path("out") : fs::path(out_dir), opt);
  return 0;
}

void print_coefficients(const char *name, const ContactCoefficients &c) {
  fmt::print("  {}\n", name);
  fmt::print("    k*n  = {:.6g} N m^-3/2\n", c.kn_star);
  fmt::print("    k*t  = {:.6g} N m^-3/2\n", c.kt_star);
  fmt::print("    g*n  = {:.6g} kg s^-1 m^-1/4\n", c.gn_star);
  fmt::print("    g*t  = {:.6g} kg s^-1 m^-1/4\n", c.gt_star);
}

int cmd_check(const std::string &config_path, const std::vector<std::string> &overrides) {
  Material mat;
  double dt = 1e-5;
  if (!config_path.empty() && is_study_config(config_path, overrides)) {
    const StudyConfig cfg = load_study_config(config_path, overrides);
    mat = cfg.material;
    dt = cfg.dt;
  } else if (!config_path.empty()) {
    const RunConfig cfg = load_run_config(config_path, overrides);
    mat = cfg.material;
    dt = cfg.time.dt;
  }
  const TableI t = table_one(mat);
  fmt::print("material: d = {:g} m, rho_g = {:g} kg/m^3, E = {:g} Pa, nu = {:g}, e = {:g}, "
             "mu_g = {:g}\n",
             mat.diameter, mat.density, mat.young, mat.poisson, mat.restitution, mat.friction);
  fmt::print("Table I (paper Appendix A), derived:\n");
  print_coefficients("grain-grain", t.grain_grain);
  print_coefficients("grain-wall (sphere-plane, also the cylinder)", t.grain_wall);
  fmt::print("beta             = {:.6g}\n", t.beta);
  fmt::print("grain mass m     = {:.6g} kg\n", t.grain_mass);
  fmt::print("Rayleigh time    = {:.6g} s\n", t.rayleigh_time);
  fmt::print("dt               = {:g} s\n", dt);
  fmt::print("dt / T_Rayleigh  = {:.4g}\n", dt / t.rayleigh_time);
  return 0;
}

std::string machine_description() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) * 1024.0;
}

// The scaling curve: the same bed cut in z and tiled in x, y, from about 2,000 to 200,000
// grains; cost per particle-step should stay flat. With several rounds every size runs once per
// round, the sizes in turn (so that a slow stretch of a noisy machine falls on all of them), and
// the table gives each size's median; peak RSS is that of the first round. Contacts per particle
// (mean over the run) show how much contact work a particle-step holds: the shallow cut beds,
// lightly confined and dragged by the bottom, loosen and keep fewer contacts than the full bed.
int cmd_bench_scale(const Particles &bed, std::int64_t steps, int rounds, bool profile) {
  struct Size {
    int tx, ty;
    double z_cut;
  };
  const Size sizes[] = {{1, 1, 0.0070}, {1, 1, 0.0140}, {1, 1, 0.0280}, {1, 1, kBenchBoxZ},
                        {2, 1, kBenchBoxZ}, {2, 2, kBenchBoxZ}, {4, 2, kBenchBoxZ},
                        {4, 3, kBenchBoxZ}};
  constexpr std::size_t kSizes = std::size(sizes);
  // Per size: ns per particle-step of each round, in total and per stage.
  struct Timing {
    std::size_t particles = 0;
    std::int64_t steps = 0;
    double rss_per_particle = 0, contacts_per_particle = 0;
    std::vector<double> total, pairs, bodies, integrate, rebuild;
  };
  std::array<Timing, kSizes> timing;
  for (int round = 1; round <= rounds; ++round)
    for (std::size_t k = 0; k < kSizes; ++k) {
      const Size &sz = sizes[k];
      Simulation sim = make_bed_benchmark(bed, sz.tx, sz.ty, sz.z_cut);
      // Each size runs at least `steps` steps and as many particle-steps as the whole bed does
      // in `steps` (the small beds' runs are otherwise too short to time on a noisy machine).
      const std::int64_t n = std::int64_t(sim.particle_count());
      const std::int64_t size_steps =
          std::max(steps, (steps * std::int64_t(bed.size()) + n - 1) / n);
      const StageTimes t0 = sim.stage_times();
      const BenchResult r = run_benchmark(sim, size_steps);
      const StageTimes &t = sim.stage_times();
      const double per = 1e9 / (double(r.particles) * double(r.steps));
      Timing &tm = timing[k];
      tm.particles = r.particles;
      tm.steps = r.steps;
      if (round == 1) tm.rss_per_particle = peak_rss_bytes() / double(r.particles);
      tm.contacts_per_particle = r.contacts_per_particle;
      tm.total.push_back(1e9 / r.particle_steps_per_s);
      tm.pairs.push_back((t.pair_forces - t0.pair_forces) * per);
      tm.bodies.push_back((t.bodies - t0.bodies) * per);
      tm.integrate.push_back((t.integrate - t0.integrate) * per);
      tm.rebuild.push_back((t.rebuild - t0.rebuild) * per);
      if (rounds > 1)
        fmt::print(stderr, "round {}/{}: {} grains, {:.1f} ns per particle-step\n", round, rounds,
                   r.particles, tm.total.back());
    }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  };
  fmt::print("{:>9} {:>7} {:>16} {:>14} {:>15} {:>15} {:>13}", "particles", "steps",
             "particle-steps/s", "ns/particle-step", "(range)", "peak RSS B/part", "contacts/part");
  if (profile)  // the same split as bench --profile, in ns per particle-step
    fmt::print(" {:>7} {:>7} {:>7} {:>7}", "pairs", "bodies", "integr", "rebuild");
  fmt::print("\n");
  for (const Timing &tm : timing) {
    const double ns = median(tm.total);
    const auto [mn, mx] = std::minmax_element(tm.total.begin(), tm.total.end());
    fmt::print("{:>9} {:>7} {:>16.4g} {:>14.1f} {:>15} {:>15.0f} {:>13.2f}", tm.particles,
               tm.steps, 1e9 / ns, ns, fmt::format("{:.1f}-{:.1f}", *mn, *mx),
               tm.rss_per_particle, tm.contacts_per_particle);
    if (profile)
      fmt::print(" {:>7.1f} {:>7.1f} {:>7.1f} {:>7.1f}", median(tm.pairs), median(tm.bodies),
                 median(tm.integrate), median(tm.rebuild));
    fmt::print("\n");
  }
  // Largest over smallest of cost(size) over the sizes: of the medians, and of each round on its
  // own (on a noisy machine the ratio of medians hides how far one pass over the sizes swings).
  const auto spread = [&](auto &&cost) {
    std::vector<double> c;
    for (const Timing &tm : timing)
      c.push_back(cost(tm));
    const auto [mn, mx] = std::minmax_element(c.begin(), c.end());
    return *mx / *mn;
  };
  std::string by_round;
  for (int round = 0; rounds > 1 && round < rounds; ++round)
    by_round += fmt::format("{}{:.2f}", round == 0 ? "; by round: " : ", ",
                            spread([&](const Timing &tm) { return tm.total[std::size_t(round)]; }));
  fmt::print("largest / smallest cost per particle-step: {:.2f}{}\n",
             spread([&](const Timing &tm) { return median(tm.total); }),
             rounds > 1 ? fmt::format(" (medians of {} rounds{})", rounds, by_round) : "");
  return 0;
}

int cmd_bench(std::string state, std::int64_t steps, bool record, bool profile, bool scale,
              int rounds, const std::string &final_state) {
  const Particles bed = state.empty() ? bench_bed() : read_particle_csv(state);
  if (scale) return cmd_bench_scale(bed, steps, rounds, profile);
  Simulation sim = make_bed_benchmark(bed);
  const BenchResult r = run_benchmark(sim, steps);
  if (!final_state.empty()) write_particle_csv(final_state, sim.particles());
  const std::size_t n = r.particles;
  nlohmann::json j = {{"benchmark", "bench-bed"},
                      {"particles", n},
                      {"steps", steps},
                      {"threads", omp_get_max_threads()},
                      {"wall_s", r.wall_s},
                      {"particle_steps_per_s", r.particle_steps_per_s},
                      {"contacts_per_particle", r.contacts_per_particle},
                      {"rebuilds", r.rebuilds},
                      {"avx512_pair_kernel", pair_forces_use_avx512()},
                      {"peak_rss_bytes", peak_rss_bytes()},
                      {"machine", machine_description()}};
  fmt::print("particles              {}\n", n);
  fmt::print("steps                  {}\n", steps);
  fmt::print("threads                {}\n", omp_get_max_threads());
  fmt::print("wall seconds           {:.3f}\n", r.wall_s);
  fmt::print("particle-steps per s   {:.4g}\n", r.particle_steps_per_s);
  fmt::print("contacts per particle  {:.3f}\n", r.contacts_per_particle);
  fmt::print("neighbour rebuilds     {}\n", r.rebuilds);
  fmt::print("pair kernel            {}\n", pair_forces_use_avx512() ? "AVX-512" : "baseline");
  if (profile) {
    const StageTimes &t = sim.stage_times();
    const double total = t.pair_forces + t.bodies + t.integrate + t.rebuild;
    fmt::print("time breakdown (s, share of stepping):\n");
    for (auto [name, v] : {std::pair{"pair forces", t.pair_forces}, {"walls+gravity", t.bodies},
                           {"integration", t.integrate}, {"list build+sort", t.rebuild}})
      fmt::print("  {:<18} {:8.3f}  {:5.1f} %\n", name, v, 100.0 * v / total);
    j["profile_s"] = {{"pair_forces", t.pair_forces},
                      {"bodies", t.bodies},
                      {"integrate", t.integrate},
                      {"rebuild", t.rebuild}};
  }
  if (record) {
    const fs::path dir = fs::path(GRANLIFT_SOURCE_DIR) / "bench";
    std::ofstream f(dir / "results.jsonl", std::ios::app);
    f << j.dump() << "\n";
    if (!f) throw std::runtime_error("cannot append to " + (dir / "results.jsonl").string());
    fmt::print("recorded in {}\n", (dir / "results.jsonl").string());
  }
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

// The cached bed of `seed` (made first if need be): its path, grains and contacts per grain on
// stdout; with `out`, a copy written there (atomically).
int cmd_bench_bed(std::uint64_t seed, const std::string &out) {
  const Particles bed = bench_bed(default_bench_bed_dir(), seed);
  const BenchResult r = [&] {
    Simulation sim = make_bed_benchmark(bed);
    return run_benchmark(sim, 1);
  }();
  fmt::print("bench bed              {}\n", bench_bed_file(default_bench_bed_dir(), seed).string());
  fmt::print("particles              {}\n", bed.size());
  fmt::print("contacts per particle  {:.3f}\n", r.contacts_per_particle);
  if (!out.empty()) {
    write_particle_csv(out, bed);
    fmt::print("written to             {}\n", out);
  }
  return 0;
}

} // namespace

int main(int argc, char **argv) {
  CLI::App app{"granlift: DEM engine and study workflow for forces on objects in granular media"};
  app.require_subcommand(1);
  int threads = 0;
  // 0 (or none given): OMP_NUM_THREADS, else all cores.
  const auto threads_option = [&](CLI::App *on) {
    on->add_option("--threads", threads,
                   "OpenMP threads (0 or none: OMP_NUM_THREADS, else all cores)")
        ->check(CLI::Range(0, 1024));
  };
  threads_option(&app);

  auto *run = app.add_subcommand("run", "run a simulation from a TOML config");
  std::string run_config, out_dir;
  std::vector<std::string> overrides;
  run->add_option("config", run_config, "config file (TOML)")->required();
  run->add_option("--out", out_dir, "output folder (default: out)");
  run->add_option("--set", overrides, "override a key: section.key=value (repeatable)");
  threads_option(run);
  bool resume = false, overwrite = false;
  run->add_flag("--resume", resume, "continue the run in --out from its checkpoint.h5");
  run->add_flag("--overwrite", overwrite, "replace a previous run's files in --out");

  auto *check = app.add_subcommand("check", "print the derived contact coefficients (Table I)");
  std::string check_config;
  check->add_option("config", check_config, "config file (default: default material)");
  check->add_option("--set", overrides, "override a key: section.key=value (repeatable)");

  auto *bench = app.add_subcommand("bench", "the standard sheared-bed benchmark (the bench bed, 16,029 grains)");
  std::int64_t bench_steps = 20000;
  bool record = false, profile = false;
  std::string state;
  bench->add_option("--steps", bench_steps, "steps to run")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 50));
  threads_option(bench);
  bench->add_option("--state", state, "state CSV (default: the bench bed, granlift bench-bed)");
  bench->add_flag("--record", record, "append the result as JSON to bench/results.jsonl");
  bench->add_flag("--profile", profile, "print the time spent in each stage");
  std::string final_state;
  bench->add_option("--final-state", final_state,
                    "write the state after the last step to this CSV (the regression fingerprints)");
  bool scale = false;
  auto *scale_flag = bench->add_flag(
      "--scale", scale,
      "run the bed tiled and cut from ~2,000 to ~200,000 grains; each size runs at least --steps "
      "steps and as many particle-steps as the whole bed in --steps");
  int rounds = 1;
  bench->add_option("--rounds", rounds,
                    "with --scale: run every size this many times, the sizes in turn, and "
                    "report each size's median, and each round's ratio")
      ->check(CLI::Range(1, 1000))
      ->needs(scale_flag);

  auto *campaign = app.add_subcommand(
      "campaign", "run a campaign of study cases (CAMPAIGN.toml), or show one (campaign status)");
  std::string campaign_file, campaign_out;
  campaign::CampaignOptions campaign_opt;
  bool dry_run = false;
  campaign->add_option("campaign", campaign_file, "campaign file (TOML)");
  campaign->add_option("--out", campaign_out, "campaign folder (cases/, campaign.json, cases.csv)");
  campaign->add_option("--jobs", campaign_opt.jobs, "cases at once (default: fill the cores)")
      ->check(CLI::Range(1, 4096));
  threads_option(campaign);
  campaign->add_flag("--resume", campaign_opt.resume,
                     "continue the campaign in --out: done cases are kept, the others resumed");
  campaign->add_flag("--overwrite", campaign_opt.overwrite, "replace a campaign in --out");
  campaign->add_flag("--dry-run", dry_run,
                     "list the cases with their grains, particle-steps and time here; run nothing");
  std::string emit;
  campaign::SlurmOptions slurm;
  campaign->add_option("--emit", emit, "write the case folders and scripts for a cluster, run nothing")
      ->check(CLI::IsMember({"slurm"}));
  campaign->add_option("--partition", slurm.partition, "with --emit slurm: the partition");
  campaign->add_option("--account", slurm.account, "with --emit slurm: the account");
  campaign->add_option("--time", slurm.time, "with --emit slurm: each task's time limit (HH:MM:SS)");
  campaign->add_option("--mem", slurm.mem, "with --emit slurm: memory per task (e.g. 4G)");
  campaign->add_option("--cpus-per-task", slurm.cpus_per_task,
                       "with --emit slurm: threads of each case (default 1)");
  campaign->add_option("--throttle", slurm.throttle,
                       "with --emit slurm: array tasks at once (default: no limit)");
  campaign->add_option("--warn-seconds", slurm.warn_seconds,
                       "with --emit slurm: seconds before the time limit at which a case "
                       "checkpoints and its task requeues itself (default 300)");
  campaign->add_option("--granlift", slurm.binary,
                       "with --emit slurm: the granlift binary on the cluster (default: granlift "
                       "on PATH; $GRANLIFT in the job overrides it)");
  auto *campaign_status = campaign->add_subcommand("status", "print a campaign's index");
  std::string status_dir;
  campaign_status->add_option("dir", status_dir, "campaign folder")->required();
  auto *campaign_collect = campaign->add_subcommand(
      "collect", "rebuild a campaign's index from its case folders (after a cluster run)");
  campaign_collect->add_option("dir", status_dir, "campaign folder")->required();

  auto *report = app.add_subcommand("report", "draw a campaign's report (figures, index.html)");
  std::string report_dir;
  report->add_option("dir", report_dir, "campaign folder")->required();

  auto *bench_bed_cmd = app.add_subcommand(
      "bench-bed", "make (once, then cached in the build folder) the benchmark's settled bed");
  std::uint64_t bed_seed = kBenchBedSeed;
  std::string bed_out;
  bench_bed_cmd->add_option("--seed", bed_seed, "pouring seed (the benchmark's: 1)");
  bench_bed_cmd->add_option("--out", bed_out, "also write the bed to this CSV file");
  threads_option(bench_bed_cmd);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError &e) {
    return app.exit(e) == 0 ? 0 : kExitInput;
  }
  set_threads(threads, !*campaign);
  try {
    if (*run) {
      if (resume && overwrite) throw InputError("--resume and --overwrite exclude each other");
      return cmd_run(run_config, out_dir, overrides, resume, overwrite);
    }
    if (*check) return cmd_check(check_config, overrides);
    if (*bench) return cmd_bench(state, bench_steps, record, profile, scale, rounds, final_state);
    if (*bench_bed_cmd) return cmd_bench_bed(bed_seed, bed_out);
    if (*campaign) {
      if (*campaign_status) {
        fmt::print("{}", campaign::status_table(campaign::read_index(status_dir)));
        return 0;
      }
      if (*campaign_collect) {
        const campaign::CampaignIndex index = campaign::collect_index(status_dir);
        fmt::print("{}", campaign::status_table(index));
        return std::all_of(index.cases.begin(), index.cases.end(),
                           [](const auto &c) { return c.status == campaign::CaseStatus::done; })
                   ? 0
                   : 1;
      }
      if (!emit.empty()) {
        if (campaign_file.empty() || campaign_out.empty())
          throw InputError("campaign --emit slurm: give the campaign file and --out DIR");
        campaign::emit_slurm(load_campaign(campaign_file), campaign_out, slurm,
                             campaign_opt.resume, campaign_opt.overwrite);
        fmt::print("wrote {0}/slurm/array.sbatch, collect.sbatch and submit.sh; submit with: "
                   "{0}/slurm/submit.sh\n",
                   campaign_out);
        return 0;
      }
      return cmd_campaign(campaign_file, campaign_out, dry_run, threads, campaign_opt);
    }
    if (*report) return cmd_report(report_dir);
  } catch (const Interrupted &e) {
    std::fprintf(stderr, "granlift: stopped by signal %d; checkpoint written, continue with "
                         "--resume\n", e.signal);
    return 128 + e.signal;
  } catch (const BlowUp &e) {
    std::fprintf(stderr, "granlift: %s\n", e.what());
    return kExitBlowUp;
  } catch (const InputError &e) {
    std::fprintf(stderr, "granlift: error: %s\n", e.what());
    return kExitInput;
  } catch (const OutputError &e) {
    std::fprintf(stderr, "granlift: error: %s\n", e.what());
    return kExitOutput;
  } catch (const std::invalid_argument &e) {
    std::fprintf(stderr, "granlift: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "granlift: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
