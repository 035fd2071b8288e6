#include "granlift/study/runner.hpp"

#include <omp.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/record_csv.hpp"
#include "granlift/io/series.hpp"
#include "granlift/io/snapshot.hpp"
#include "granlift/measure/angular_stress.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/on_parts.hpp"
#include "granlift/run_control.hpp"
#include "granlift/run_session.hpp"
#include "granlift/study/checkpoint.hpp"
#include "granlift/study/packing.hpp"
#include "granlift/study/protocol.hpp"
#include "granlift/study/summary.hpp"

namespace granlift::study {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}


std::string quote_shell(const std::string &s) {
  std::string out = "'";
  for (const char c : s)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// "uniform, polydispersity 0.1" or "truncated normal, s = 0.0566 cut at 2 s (std 0.05 d)".
std::string sizes_text(const StudySection &s) {
  if (s.size_distribution == SizeLaw::uniform)
    return fmt::format("uniform, polydispersity {:g}", s.polydispersity);
  return fmt::format("truncated normal, s = {:g} cut at {:g} s (std {:.3g} d)", s.size_std,
                     s.size_cut, std::sqrt(s.bulk_sizes().variance()));
}

void log_header(StudyLog &log, const StudyConfig &cfg, const StudyGeometry &geo,
                const Domain *domain) {
  const StudySection &s = cfg.study;
  log.print("granlift study: mode {}, D/d = {:.4g} (D = {:.4g} m), target h/D = {:.4g}, axis "
            "at {:.4g} D",
            mode_name(s.mode), s.D_over_d, geo.D, s.depth_over_D, s.axis_height_over_D);
  log.print("box {:g} x {:g} x {:g} d = {:.4g} x {:.4g} x {:.4g} m: {:.2f} x {:.2f} x {:.2f} of "
            "the paper's 140 x 10 x 120 d; Lx = {:.3g} D",
            s.box_d[0], s.box_d[1], s.box_d[2], geo.Lx, geo.Ly, geo.Lz, s.box_d[0] / kPaperBox[0],
            s.box_d[1] / kPaperBox[1], s.box_d[2] / kPaperBox[2], geo.Lx / geo.D);
  log.print("drive: U0 = {:g} m/s for {:g} D ({:.4g} s, {} steps of {:g} s = {:.3g} of the "
            "Rayleigh time), steady after {:g} D; seed {}, grain sizes {}, {}",
            s.U0, s.displacement_D, s.displacement_D * geo.D / s.U0,
            std::llround(s.displacement_D * geo.D / (s.U0 * cfg.time.dt)), cfg.time.dt,
            cfg.time.dt / rayleigh_time(cfg.material), s.steady_after_D, s.seed, sizes_text(s),
            layout_text(domain));
  if (has_lid(s.mode))
    log.print("lid: density ratio rho*_g / rho_g = {:g}", s.lid_density_ratio);
  if (s.pour_friction != cfg.material.friction ||
      s.pour_rolling_friction != cfg.material.rolling_friction)
    log.print("pouring with grain friction {:g} and rolling friction {:g}, restored to {:g} and "
              "{:g} before the lid and the settling",
              s.pour_friction, s.pour_rolling_friction, cfg.material.friction,
              cfg.material.rolling_friction);
  for (const std::string &w : cfg.warnings)
    log.warn(w);
}

void log_measure(StudyLog &log, const StudyConfig &cfg, const StudyGeometry &geo,
                 const BedMeasure &m, std::int64_t step) {
  const double d = geo.d, D = geo.D;
  log.print("bed: surface at {:.3f} d, h = {:.4g} m = {:.4g} D; phi_bulk = {:.4f}, rho = phi "
            "rho_g = {:.5g} kg/m^3",
            m.surface / d, m.h, m.h / D, m.phi_bulk, m.rho_bulk);
  if (has_lid(cfg.study.mode))
    log.print("lid load {:.5g} Pa = rho g x {:.4g} D", m.lid_load,
              m.lid_load / (m.rho_bulk * kGravity) / D);
  log.print("h~ = {:.4g} m = {:.4g} D ({}); P0 = rho g h~ = {:.5g} Pa; inertial number I = (U0/D) "
            "d / sqrt(P0/rho_g) = {:.3g}",
            m.h_tilde, m.h_tilde / D, mode_name(cfg.study.mode), m.P0, m.inertial_number);
  log.print("particles: {} ({} bulk, {} bottom, {} lid)", m.bulk + m.bottom + m.lid, m.bulk,
            m.bottom, m.lid);
  if (m.inertial_number > 1e-2)
    log.warn(fmt::format("step {}: I = {:.3g} > 1e-2: the drive may not be quasi-static "
                         "(physics.md §3); lower study.U0 (said once; the run goes on)",
                         step, m.inertial_number));
  if (m.phi_bulk < 0.55 || m.phi_bulk > 0.66)
    log.warn(fmt::format("phi_bulk = {:.4f} is outside the usual 0.55-0.66 of a poured bed",
                         m.phi_bulk));
}

void make_figures(StudyLog &log, const StudyConfig &cfg, const fs::path &out,
                  const StudyRunOptions &opt) {
  if (!cfg.output.plots) {
    log.print("figures: not asked for (output.plots = false)");
    return;
  }
  if (opt.plot_script.empty()) {
    log.print("figures: skipped (no plotting script configured)");
    return;
  }
  if (!fs::exists(opt.python)) {
    log.print("figures: skipped ({} not found; install Debian's python3, python3-matplotlib, "
              "python3-h5py)",
              opt.python.string());
    return;
  }
  if (!fs::exists(opt.plot_script)) {
    log.print("figures: skipped ({} is missing)", opt.plot_script.string());
    return;
  }
  const std::string cmd =
      fmt::format("{} {} {}", quote_shell(opt.python.string()),
                  quote_shell(opt.plot_script.string()), quote_shell(out.string()));
  log.print("figures: {}", cmd);
  log.flush();
  const int st = std::system(cmd.c_str());
  const int rc = st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  if (rc == 0)
    log.print("figures: written to {}", (out / "figures").string());
  else if (rc == 3)
    log.print("figures: skipped (numpy or matplotlib cannot be imported: install Debian's "
              "python3-numpy, python3-matplotlib)");
  else
    log.warn(fmt::format("figures: {} exited with status {}", opt.plot_script.string(), rc));
}

// The study's protocol (physics.md §3) as its phases, each a method, around a RunSession.
class StudyRun {
public:
  StudyRun(const StudyConfig &cfg, const fs::path &out, const StudyRunOptions &opt)
      : cfg_(cfg), s_(cfg.study), geo_(study_geometry(cfg)), opt_(opt),
        session_(out, {opt.resume, opt.overwrite, opt.echo, opt.domain}, cfg.checks, cfg.checkpoint,
                 {"config.resolved.toml", "packing.csv", "packing.json", "packing.h5", "forces.csv",
                  "summary.json", "stress_angular.csv", "fields.h5", "fields.xdmf", "series.csv",
                  "final_state.csv", "snapshots.xdmf"},
                 {"figures", "snapshots"}) {}

  nlohmann::json run() {
    open();
    try {
      if (run_.phase == RunPhase::prepare)
        prepare();
      if (run_.phase == RunPhase::settle_no_gravity)
        settle_without_gravity();
      if (run_.phase == RunPhase::drive)
        drive();
      return results();
    } catch (const Interrupted &) {
      throw;
    } catch (const std::exception &e) {
      log().record(fmt::format("granlift: study failed: {}", e.what()));
      throw;
    }
  }

private:
  StudyLog &log() { return session_.log(); }
  Bed &bed() { return *bed_; }

  // A resumed run takes its state from the checkpoint, read before anything is written.
  void open() {
    std::optional<Checkpoint> resumed;
    if (session_.resuming()) {
      resumed.emplace(read_checkpoint(session_.checkpoint_file(), cfg_, geo_, opt_.domain));
      run_ = resumed->run;
      bed_ = std::move(resumed->bed);
      session_.health() = run_.health;
    }
    session_.open_log();
    if (resumed) {
      log().print("resumed from {} at step {} ({})", session_.checkpoint_file().string(),
                  bed().sim.step_count(), layout_text(opt_.domain));
    } else {
      lead_writes(opt_.domain, [&] {
        write_file_atomic(session_.out() / "config.resolved.toml", to_toml(cfg_));
      });
      log_header(log(), cfg_, geo_, opt_.domain);
    }
    if (resumed && run_.phase >= RunPhase::drive) {
      make_accumulators();
      if (angular_ && resumed->angular)
        angular_->restore(*resumed->angular);
      if (fields_ && resumed->field_sums)
        fields_->restore(resumed->field_samples, *resumed->field_sums);
    }
    session_.start_at(bed_ ? bed().sim.step_count() : 0);
    if (bed_)
      attach(bed());
  }

  void make_accumulators() {
    if (cfg_.output.angular_stress)
      angular_.emplace();
    if (cfg_.fields.enabled) {
      FieldGridOptions fo;
      fo.nx = int(cfg_.fields.grid[0]);
      fo.ny = int(cfg_.fields.grid[1]);
      fo.nz = int(cfg_.fields.grid[2]);
      fo.window_radius = cfg_.fields.window_d * geo_.d;
      fo.far_field_vx = s_.U0;
      fields_.emplace(geo_.box, fo);
    }
  }

  // The protocol's check points: the session's blow-up checks and checkpoints.
  void attach(Bed &b) {
    b.at_check = [this, &b] { session_.check_point(b.sim, [this, &b] { save(b); }); };
  }
  void save(const Bed &b) {
    RunState snapshot = run_;
    snapshot.wall_before = run_.wall_before + seconds_since(t_start_);
    snapshot.health = session_.health();
    write_checkpoint(session_.checkpoint_file(), cfg_, snapshot, b, angular_ ? &*angular_ : nullptr,
                     fields_ ? &*fields_ : nullptr);
  }

  // Steps 1-4, and the packing written.
  void prepare() {
    prepare_bed(bed_, cfg_, geo_, log(), run_.prepare, [this](Bed &b) { attach(b); },
                opt_.domain);
    save_packing(session_.out() / "packing.csv", bed(), cfg_, geo_);
    log().print("packing written to {} (+ packing.json, packing.h5)",
                (session_.out() / "packing.csv").string());
    run_.settled = bed().settled;
    if (s_.mode == StudyMode::lid_no_gravity) {
      switch_off_bulk_gravity(bed().sim);
      log().print("gravity off for the bulk and the bottom, on for the lid");
    }
    run_.phase = RunPhase::settle_no_gravity;
  }

  // lid_no_gravity: the bed settled again without bulk gravity; every mode: the bed measured
  // and the drive started (step 5).
  void settle_without_gravity() {
    if (s_.mode == StudyMode::lid_no_gravity)
      run_.settled = settle(bed(), cfg_, s_.settle_energy, log(), "settle without bulk gravity",
                            run_.settle_no_gravity)
                         .settled &&
                     run_.settled;
    run_.measure = measure_bed(bed(), cfg_, geo_);
    log_measure(log(), cfg_, geo_, run_.measure, bed().sim.step_count());
    run_.n_drive =
        std::max<std::int64_t>(1, std::llround(s_.displacement_D * geo_.D / (s_.U0 * cfg_.time.dt)));
    run_.step0 = bed().sim.step_count();
    run_.k = 0;
    start_drive(bed().sim, s_.U0);
    make_accumulators();
    run_.particle_steps_drive0 = bed().particle_steps;
    run_.phase = RunPhase::drive;
  }

  void sample_row(std::int64_t k) {
    const auto f = bed().sim.cylinder_force();
    const double t = double(k) * cfg_.time.dt;
    run_.rows.push_back(
        {k, t, s_.U0 * t / geo_.D, f[0], f[2], f[1], bed().sim.cylinder_contacts()});
  }
  void snapshot(std::int64_t k) {
    if (cfg_.output.snapshot_every == 0 || k % cfg_.output.snapshot_every != 0)
      return;
    const Particles &all = bed().sim.all_particles();
    lead_writes(opt_.domain, [&] {
      write_particle_snapshot(session_.out(), all, k, double(k) * cfg_.time.dt);
    });
  }

  // Step 5: the drive, sampling forces, and in the steady window the angular stress and the
  // coarse-grained fields.
  void drive() {
    const std::int64_t n_drive = run_.n_drive;
    if (run_.k == 0 && run_.rows.empty()) {
      sample_row(0);
      snapshot(0);
      log().print("drive: {} steps, bottom{} at U0 = {:g} m/s along +x", n_drive,
                  has_lid(s_.mode) ? " and lid" : "", s_.U0);
    }
    Progress progress(log(), "drive", n_drive);
    progress.starting_at(run_.k);
    const auto t_drive = clock_type::now();
    const double drive_wall_before = run_.drive_wall_before;
    for (std::int64_t k = run_.k + 1; k <= n_drive; ++k) {
      const double disp = s_.U0 * double(k) * cfg_.time.dt / geo_.D;
      const bool steady = disp >= s_.steady_after_D;
      const bool field_sample = fields_ && steady && k % cfg_.fields.every == 0;
      bed().sim.keep_pair_forces(field_sample);
      bed().step();
      if (k % s_.sample_every == 0 || k == n_drive)
        sample_row(k);
      if (steady && angular_ && k % cfg_.output.angular_every == 0)
        angular_->sample(bed().sim);
      if (field_sample)
        fields_->sample(bed().sim);
      snapshot(k);
      if (k % 500 == 0 || k == n_drive)
        progress.update(k, fmt::format("{:.2f} D, drag {:.4g} N, lift {:.4g} N", disp,
                                       run_.rows.back().drag, run_.rows.back().lift));
      run_.k = k;
      run_.drive_wall_before = drive_wall_before + seconds_since(t_drive);
      if (k < n_drive)
        bed().check_point();
    }
    run_.phase = RunPhase::results;
  }

  nlohmann::json results();
  void write_forces();
  void log_results(const nlohmann::json &j, const SteadyStats &st, double wall, double drive_pps);
  std::optional<AngularSummary> write_angular();
  std::optional<std::int64_t> write_fields();

  const StudyConfig &cfg_;
  const StudySection &s_;
  const StudyGeometry geo_;
  const StudyRunOptions &opt_;
  const clock_type::time_point t_start_ = clock_type::now();
  RunSession session_;
  RunState run_;
  std::optional<Bed> bed_;
  std::optional<AngularStress> angular_;
  std::optional<FieldGrid> fields_;
};

void StudyRun::write_forces() {
  write_file_atomic(session_.out() / "forces.csv", record_csv_text(run_.rows));
}

void StudyRun::log_results(const nlohmann::json &j, const SteadyStats &st, double wall,
                           double drive_pps) {
  const HealthRecord &health = session_.health();
  const Simulation &sim = bed().sim;
  log().print("blow-up checks (every {} steps): deepest contact {:.3g} of the smaller diameter at "
              "step {} {}; fastest grain {:.3g} m/s at step {}",
              cfg_.checks.every, health.peak_overlap, health.peak_step, health.peak_contact,
              health.max_speed, health.max_speed_step);
  log().print(
      "steady window {:.3g}-{:.3g} D ({} samples): drag {:.5g} N (std {:.3g}, s.e. {:.2g}), "
      "lift {:.5g} N (std {:.3g}, s.e. {:.2g})",
      s_.steady_after_D, run_.rows.back().displacement, st.samples, st.drag.mean, st.drag.std,
      st.drag.sem, st.lift.mean, st.lift.std, st.lift.sem);
  log().print("Cd = drag / (rho g h~ D L) = {:.4g} (std {:.3g}, s.e. {:.2g}); lift / buoyancy = "
              "{:.4g} (std {:.3g}, s.e. {:.2g}); phi after the drive {:.4f}",
              double(j["Cd"]), double(j["Cd_std"]), double(j["Cd_sem"]),
              double(j["lift_over_buoyancy"]), double(j["lift_over_buoyancy_std"]),
              double(j["lift_over_buoyancy_sem"]), double(j["phi_bulk_after_drive"]));
  log().print("done: {} particles, {} steps ({} in the drive), {}, {:.3g} particle-steps/s "
              "({:.3g} in the drive) on {}",
              sim.box_grain_count(), sim.step_count(), sim.step_count() - run_.step0,
              format_duration(wall), double(j["particle_steps_per_s"]), drive_pps,
              layout_text(opt_.domain));
}

// The output files and summary.json's content.
nlohmann::json StudyRun::results() {
  const double drive_wall = run_.drive_wall_before;
  const double drive_pps =
      (bed().particle_steps - run_.particle_steps_drive0) / std::max(drive_wall, 1e-9);
  const SteadyStats st = steady_stats(run_.rows, s_.steady_after_D);
  const BedMeasure after = measure_bed(bed(), cfg_, geo_);
  const double wall = run_.wall_before + seconds_since(t_start_);
  const Simulation &sim = bed().sim;
  lead_writes(opt_.domain, [&] { write_forces(); });
  const std::optional<AngularSummary> angular = write_angular();
  const std::optional<std::int64_t> field_samples = write_fields();
  const nlohmann::json j = summary_json({.cfg = cfg_,
                                         .geo = geo_,
                                         .bed = run_.measure,
                                         .after = after,
                                         .steady = st,
                                         .steady_end_D = run_.rows.back().displacement,
                                         .particles = sim.box_grain_count(),
                                         .steps = sim.step_count(),
                                         .drive_steps = sim.step_count() - run_.step0,
                                         .wall = wall,
                                         .drive_wall = drive_wall,
                                         .particle_steps = double(bed().particle_steps),
                                         .drive_particle_steps_per_s = drive_pps,
                                         .threads = omp_get_max_threads(),
                                         .ranks = opt_.domain ? opt_.domain->parts() : 1,
                                         .settled = run_.settled,
                                         .health = session_.health(),
                                         .angular = angular,
                                         .fields_samples = field_samples});
  log_results(j, st, wall, drive_pps);
  const fs::path &out = session_.out();
  const Particles &final_state = sim.all_particles();
  if (sim.step_count() % cfg_.output.series_every != 0)
    bed().series += series_row(sim);
  lead_writes(opt_.domain, [&] {
    write_file_atomic(out / "summary.json", j.dump(2) + "\n");
    write_particle_csv(out / "final_state.csv", final_state);
    write_file_atomic(out / "series.csv", bed().series);
  });
  session_.finish();
  log().print("wrote {}", out.string());
  if (is_lead(opt_.domain))
    make_figures(log(), cfg_, out, opt_);
  return j;
}

// Angular stress (Eq. A4) and the Eq. (4) model from it.
std::optional<AngularSummary> StudyRun::write_angular() {
  const double P0 = run_.measure.P0;
  if (!angular_ || angular_->samples() == 0 || P0 <= 0)
    return std::nullopt;
  lead_writes(opt_.domain,
              [&] { angular_->write_csv(session_.out() / "stress_angular.csv", P0); });
  const AngularStressResults a = angular_->results();
  std::vector<double> sn(a.sigma_n.size());
  for (std::size_t k = 0; k < sn.size(); ++k)
    sn[k] = a.sigma_n[k] / P0;
  const std::size_t M = sn.size();
  // θ = 0 and π fall between two bins: the mean of the two around each.
  const AngularSummary out = {0.5 * (sn[M - 1] + sn[0]), 0.5 * (sn[M / 2 - 1] + sn[M / 2]),
                              eq4_lift_over_buoyancy(a.theta, sn), angular_->samples()};
  log().print("angular stress: {} samples; sigma_n(0)/P0 = {:.3g}, sigma_n(pi)/P0 = {:.3g}, "
              "Eq. (4) lift/buoyancy = {:.3g}",
              out.samples, out.front, out.rear, out.eq4);
  return out;
}

std::optional<std::int64_t> StudyRun::write_fields() {
  if (!fields_ || fields_->samples() == 0)
    return std::nullopt;
  lead_writes(opt_.domain, [&] { fields_->write(session_.out() / "fields.h5"); });
  log().print("fields: {} samples on {} x {} x {} points (R = {:g} d) -> fields.h5, fields.xdmf",
              fields_->samples(), cfg_.fields.grid[0], cfg_.fields.grid[1], cfg_.fields.grid[2],
              cfg_.fields.window_d);
  return fields_->samples();
}

} // namespace

nlohmann::json run_study(const StudyConfig &cfg, const std::filesystem::path &out,
                         const StudyRunOptions &opt) {
  return StudyRun(cfg, out, opt).run();
}

int run_study_command(const std::filesystem::path &config, const std::filesystem::path &out_dir,
                      const std::vector<std::string> &overrides, const StudyRunOptions &options) {
  const StudyConfig cfg = load_study_config(config, overrides);
  run_study(cfg, out_dir.empty() ? fs::path("out") : out_dir, options);
  return 0;
}

} // namespace granlift::study
