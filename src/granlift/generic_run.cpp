#include "granlift/generic_run.hpp"

#include <chrono>
#include <string>

#include <fmt/format.h>

#include "granlift/io/archive.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/series.hpp"
#include "granlift/io/snapshot.hpp"
#include "granlift/io/state_archive.hpp"
#include "granlift/on_parts.hpp"
#include "granlift/run_control.hpp"
#include "granlift/run_session.hpp"
#include "granlift/study/log.hpp"

namespace granlift {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

constexpr const char *kFormat = "granlift-run-checkpoint";
constexpr std::uint64_t kVersion = 3; // 3: pairs.nft_x.. (were pairs.cx..)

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
  s.gravity = cfg.gravity.g;
  s.skin = cfg.neighbor.skin;
  if (cfg.bottom_wall)
    s.walls.push_back(
        {cfg.bottom_wall->z, true, cfg.bottom_wall->velocity[0], cfg.bottom_wall->velocity[1]});
  if (cfg.cylinder)
    s.cylinder =
        Cylinder{cfg.cylinder->center[0], cfg.cylinder->center[1], 0.5 * cfg.cylinder->diameter};
  return s;
}

namespace {

// What a generic run's checkpoint holds besides its config: the engine's state and the series.
struct GenericRun {
  Simulation sim;
  std::string series;
};

GenericRun resume_generic(const RunConfig &cfg, const fs::path &checkpoint, Domain *domain) {
  try {
    const Archive a = Archive::read(checkpoint, kFormat, kVersion);
    if (a.text("config") != results_toml(cfg))
      throw InputError(fmt::format("cannot resume from {}: it was written for another config "
                                   "(resume with the config of the run)",
                                   checkpoint.string()));
    return {Simulation(run_setup(cfg), get_state(a, "sim."), domain), a.text("series")};
  } catch (const InputError &) {
    throw;
  } catch (const std::exception &e) {
    throw InputError(fmt::format("cannot resume from {}: {}", checkpoint.string(), e.what()));
  }
}

GenericRun start_generic(const RunConfig &cfg, const fs::path &out, Domain *domain) {
  Particles particles = read_particle_csv(cfg.particles.file);
  SimulationSetup setup = run_setup(cfg);
  check_particles_in_box(particles, setup.box);
  lead_writes(domain, [&] { write_file_atomic(out / "config.resolved.toml", to_toml(cfg)); });
  GenericRun run{Simulation(std::move(setup), std::move(particles), domain), {}};
  // Grains sunk into the wall or the cylinder (grain-grain overlaps were checked on reading).
  if (const auto what = run.sim.inspect(cfg.checks.max_overlap_d).failure)
    throw InputError(fmt::format("'particles.file' {}: the initial state is refused: {}",
                                 cfg.particles.file.string(), *what));
  run.series = std::string(kSeriesHeader) + "\n" + series_row(run.sim);
  return run;
}

void save_generic(const RunConfig &cfg, const GenericRun &run, const fs::path &checkpoint) {
  Archive a;
  a.put_text("config", results_toml(cfg));
  a.put_text("series", run.series);
  put_state(a, "sim.", run.sim.state());  // collective on a part
  lead_writes(run.sim.domain(), [&] { a.write(checkpoint, kFormat, kVersion); });
}

// The particles as a snapshot file of step `step` (collective on a part; the lead writes).
void snapshot(const fs::path &out, const Simulation &sim, std::int64_t step) {
  const Particles &all = sim.all_particles();
  lead_writes(sim.domain(), [&] { write_particle_snapshot(out, all, step, double(step) * sim.setup().dt); });
}

} // namespace

void run_generic(const RunConfig &cfg, const fs::path &out, const GenericRunOptions &opt) {
  RunSession session(out, {opt.resume, opt.overwrite, opt.echo, opt.domain}, cfg.checks, cfg.checkpoint,
                     {"config.resolved.toml", "series.csv", "final_state.csv", "snapshots.xdmf"},
                     {"snapshots"});
  GenericRun run =
      session.resuming() ? resume_generic(cfg, session.checkpoint_file(), opt.domain)
                         : start_generic(cfg, out, opt.domain);
  Simulation &sim = run.sim;
  study::StudyLog &log = session.open_log();
  sim.keep_pair_forces(false); // a generic run measures no pair forces
  const std::int64_t first = sim.step_count() + 1, steps = cfg.time.steps;
  log.print("granlift run: {} particles, {} steps of {:g} s, {}{}", sim.box_grain_count(), steps,
            cfg.time.dt, layout_text(opt.domain),
            session.resuming() ? fmt::format(", resumed at step {}", first - 1) : "");
  if (first == 1 && cfg.output.snapshot_every > 0)
    snapshot(out, sim, 0);
  session.start_at(first - 1);
  study::Progress progress(log, "steps", steps, 5.0);
  progress.starting_at(first - 1);
  const auto t0 = clock_type::now();
  for (std::int64_t s = first; s <= steps; ++s) {
    sim.step();
    if (s % cfg.output.series_every == 0 || s == steps)
      run.series += series_row(sim);
    if (cfg.output.snapshot_every > 0 && s % cfg.output.snapshot_every == 0)
      snapshot(out, sim, s);
    progress.update(s);
    if (s < steps)
      session.check_point(sim, [&] { save_generic(cfg, run, session.checkpoint_file()); });
    else
      session.check(sim);
  }
  const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
  const Particles &final_state = sim.all_particles();
  lead_writes(opt.domain, [&] {
    write_file_atomic(out / "series.csv", run.series);
    write_particle_csv(out / "final_state.csv", final_state);
  });
  session.finish();
  const HealthRecord &record = session.health();
  if (record.peak_step >= 0)
    log.print("blow-up checks: deepest contact {:.3g} of the smaller diameter at step {}, fastest "
              "grain {:.3g} m/s at step {}",
              record.peak_overlap, record.peak_step, record.max_speed, record.max_speed_step);
  log.print("done in {}: {:.3g} particle-steps/s; wrote {}", study::format_duration(wall),
            wall > 0 ? double(sim.box_grain_count()) * double(steps - first + 1) / wall : 0.0,
            out.string());
}

} // namespace granlift
