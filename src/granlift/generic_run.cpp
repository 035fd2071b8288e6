#include "granlift/generic_run.hpp"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <fmt/format.h>

#include "granlift/io/archive.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/series.hpp"
#include "granlift/io/snapshot.hpp"
#include "granlift/io/state_archive.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/log.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

constexpr const char *kFormat = "granlift-run-checkpoint";
constexpr std::uint64_t kVersion = 2;  // 2: no reverse pair index

// The config as far as it decides the results (checkpoint and check intervals may differ
// between the sessions of one run).
std::string results_toml(const RunConfig &cfg) {
  RunConfig c = cfg;
  c.checkpoint = CheckpointSection{};
  c.checks = ChecksSection{};
  return to_toml(c);
}

} // namespace

SimulationSetup run_setup(const RunConfig &cfg) {
  SimulationSetup s;
  s.box.lo[0] = cfg.domain.x[0], s.box.hi[0] = cfg.domain.x[1];
  s.box.lo[1] = cfg.domain.y[0], s.box.hi[1] = cfg.domain.y[1];
  s.box.lo[2] = cfg.domain.z[0], s.box.hi[2] = cfg.domain.z[1];
  s.material = cfg.material;
  s.dt = cfg.time.dt;
  s.gravity = cfg.gravity;
  s.skin = cfg.neighbor.skin;
  if (cfg.bottom_wall)
    s.walls.push_back(
        {cfg.bottom_wall->z, true, cfg.bottom_wall->velocity[0], cfg.bottom_wall->velocity[1]});
  if (cfg.cylinder)
    s.cylinder =
        Cylinder{cfg.cylinder->center[0], cfg.cylinder->center[1], 0.5 * cfg.cylinder->diameter};
  return s;
}

void run_generic(const RunConfig &cfg, const fs::path &out, const GenericRunOptions &opt) {
  prepare_run_folder(
      out, opt.resume, opt.overwrite,
      {"config.resolved.toml", "series.csv", "final_state.csv", "checkpoint.h5", "snapshots.xdmf"},
      {"snapshots"});
  const fs::path checkpoint = out / "checkpoint.h5";
  std::optional<Simulation> sim;
  std::string series;
  if (opt.resume) {
    try {
      const Archive a = Archive::read(checkpoint, kFormat, kVersion);
      const std::string stored = a.text("config");
      if (stored != results_toml(cfg))
        throw InputError(fmt::format("cannot resume from {}: it was written for another config "
                                     "(resume with the config of the run)",
                                     checkpoint.string()));
      sim.emplace(run_setup(cfg), get_state(a, "sim."));
      series = a.text("series");
    } catch (const InputError &) {
      throw;
    } catch (const std::exception &e) {
      throw InputError(fmt::format("cannot resume from {}: {}", checkpoint.string(), e.what()));
    }
  } else {
    Particles particles = read_particle_csv(cfg.particles_file);
    SimulationSetup setup = run_setup(cfg);
    check_particles_in_box(particles, setup.box);
    write_file_atomic(out / "config.resolved.toml", to_toml(cfg));
    sim.emplace(std::move(setup), std::move(particles));
    // Grains sunk into the wall or the cylinder (grain-grain overlaps were checked on reading).
    if (const auto what = sim->inspect(cfg.checks.max_overlap_d).failure)
      throw InputError(fmt::format("'particles.file' {}: the initial state is refused: {}",
                                   cfg.particles_file.string(), *what));
    series = std::string(kSeriesHeader) + "\n" + series_row(*sim);
  }
  sim->keep_pair_forces(false);  // a generic run measures no pair forces
  const std::int64_t first = sim->step_count() + 1, steps = cfg.time.steps;
  if (opt.echo)
    std::fprintf(stderr, "granlift run: %zu particles, %lld steps of %g s, %d threads%s\n",
                 sim->particles().size(), (long long)steps, cfg.time.dt, omp_get_max_threads(),
                 opt.resume ? fmt::format(", resumed at step {}", first - 1).c_str() : "");
  if (first == 1 && cfg.output.snapshot_every > 0)
    write_particle_snapshot(out, sim->particles(), 0, 0.0);

  // The scheduled checks keep a record and warn once on stderr; the one before a checkpoint
  // only guards it.
  HealthRecord record;
  const auto health = [&](bool scheduled) {
    const auto warning = check_sound(*sim, cfg.checks, checkpoint, scheduled ? &record : nullptr);
    if (warning && opt.echo) std::fprintf(stderr, "warning: %s\n", warning->c_str());
  };
  const auto save = [&] {
    health(false);
    Archive a;
    a.put_text("config", results_toml(cfg));
    a.put_text("series", series);
    put_state(a, "sim.", sim->state());
    a.write(checkpoint, kFormat, kVersion);
  };

  SignalGuard signals;
  std::int64_t last_checkpoint = first - 1;
  const auto t0 = clock_type::now();
  auto last_print = t0;
  for (std::int64_t s = first; s <= steps; ++s) {
    sim->step();
    if (s % cfg.output.every == 0 || s == steps)
      series += series_row(*sim);
    if (cfg.output.snapshot_every > 0 && s % cfg.output.snapshot_every == 0)
      write_particle_snapshot(out, sim->particles(), s, sim->time());
    if (s % cfg.checks.every == 0)
      health(true);
    if (s == steps)
      break;
    const int sig = pending_signal();
    if (sig != 0 || (cfg.checkpoint.every > 0 && s - last_checkpoint >= cfg.checkpoint.every)) {
      save();
      last_checkpoint = s;
    }
    if (sig != 0) {
      std::fprintf(stderr, "granlift run: stopped by %s at step %lld; checkpoint written to %s\n",
                   signal_name(sig), (long long)s, checkpoint.c_str());
      throw Interrupted(sig);
    }
    if (opt.echo && std::chrono::duration<double>(clock_type::now() - last_print).count() > 5) {
      last_print = clock_type::now();
      const double el = std::chrono::duration<double>(last_print - t0).count();
      std::fprintf(stderr, "  step %lld / %lld (%.1f %%), elapsed %s, about %s left\n",
                   (long long)s, (long long)steps, 100.0 * double(s) / double(steps),
                   study::format_duration(el).c_str(),
                   study::format_duration(el * double(steps - s) / double(s - first + 1)).c_str());
    }
  }
  const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
  write_file_atomic(out / "series.csv", series);
  write_particle_csv(out / "final_state.csv", sim->particles());
  if (!cfg.checkpoint.keep) {
    std::error_code ec;
    fs::remove(checkpoint, ec);
  }
  if (opt.echo && record.peak_step >= 0)
    std::fprintf(stderr, "blow-up checks: deepest contact %.3g of the smaller diameter at step "
                 "%lld, fastest grain %.3g m/s at step %lld\n",
                 record.peak_overlap, (long long)record.peak_step, record.max_speed,
                 (long long)record.max_speed_step);
  if (opt.echo)
    std::fprintf(stderr, "done in %s: %.3g particle-steps/s; wrote %s\n",
                 study::format_duration(wall).c_str(),
                 wall > 0 ? double(sim->particles().size()) * double(steps - first + 1) / wall
                          : 0.0,
                 out.string().c_str());
}

} // namespace granlift
