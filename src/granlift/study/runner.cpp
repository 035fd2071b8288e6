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
#include "granlift/io/series.hpp"
#include "granlift/io/snapshot.hpp"
#include "granlift/measure/angular_stress.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/run_control.hpp"
#include "granlift/study/checkpoint.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// The paper's box (Sec. III A), in grain diameters.
constexpr double kPaperBox[3] = {140, 10, 120};

struct MeanStd {
  double mean = 0, std = 0;
  double sem = 0; // standard error of the mean from 10 block means (correlated samples)
};
template <class F> MeanStd mean_std(const std::vector<ForceRow> &rows, F &&value) {
  MeanStd r;
  if (rows.empty())
    return r;
  for (const ForceRow &row : rows)
    r.mean += value(row);
  r.mean /= double(rows.size());
  double ss = 0;
  for (const ForceRow &row : rows)
    ss += (value(row) - r.mean) * (value(row) - r.mean);
  r.std = rows.size() > 1 ? std::sqrt(ss / double(rows.size() - 1)) : 0.0;
  constexpr std::size_t kBlocks = 10;
  if (rows.size() >= 2 * kBlocks) {
    std::vector<double> block(kBlocks, 0.0);
    const std::size_t per = rows.size() / kBlocks;
    for (std::size_t b = 0; b < kBlocks; ++b) {
      for (std::size_t k = b * per; k < (b + 1) * per; ++k)
        block[b] += value(rows[k]);
      block[b] /= double(per);
    }
    double bm = 0, bs = 0;
    for (double v : block)
      bm += v / kBlocks;
    for (double v : block)
      bs += (v - bm) * (v - bm);
    r.sem = std::sqrt(bs / double(kBlocks - 1) / double(kBlocks));
  } else {
    r.sem = rows.size() > 1 ? r.std / std::sqrt(double(rows.size())) : 0.0;
  }
  return r;
}

std::string quote_shell(const std::string &s) {
  std::string out = "'";
  for (const char c : s)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void log_header(StudyLog &log, const StudyConfig &cfg, const StudyGeometry &geo) {
  const StudySection &s = cfg.study;
  log.print("granlift study: mode {}, D/d = {:.4g} (D = {:.4g} m), target h/D = {:.4g}, axis "
            "at {:.4g} D",
            mode_name(s.mode), s.D_over_d, geo.D, s.depth_over_D, s.axis_height_over_D);
  log.print("box {:g} x {:g} x {:g} d = {:.4g} x {:.4g} x {:.4g} m: {:.2f} x {:.2f} x {:.2f} of "
            "the paper's 140 x 10 x 120 d; Lx = {:.3g} D",
            s.box_d[0], s.box_d[1], s.box_d[2], geo.Lx, geo.Ly, geo.Lz, s.box_d[0] / kPaperBox[0],
            s.box_d[1] / kPaperBox[1], s.box_d[2] / kPaperBox[2], geo.Lx / geo.D);
  log.print("drive: U0 = {:g} m/s for {:g} D ({:.4g} s, {} steps of {:g} s), steady after {:g} D; "
            "seed {}, polydispersity {:g}, {} threads",
            s.U0, s.displacement_D, s.displacement_D * geo.D / s.U0,
            std::llround(s.displacement_D * geo.D / (s.U0 * cfg.dt)), cfg.dt, s.steady_after_D,
            s.seed, s.polydispersity, omp_get_max_threads());
  if (has_lid(s.mode))
    log.print("lid: density ratio rho*_g / rho_g = {:g}", s.lid_density_ratio);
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

std::string read_text(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

} // namespace

nlohmann::json run_study(const StudyConfig &cfg, const std::filesystem::path &out,
                         const StudyRunOptions &opt) {
  const auto t_start = clock_type::now();
  prepare_run_folder(out, opt.resume, opt.overwrite,
                     {"config.resolved.toml", "log.txt", "packing.csv", "packing.json",
                      "packing.h5", "forces.csv", "summary.json", "stress_angular.csv", "fields.h5",
                      "fields.xdmf", "series.csv", "final_state.csv", "checkpoint.h5",
                      "snapshots.xdmf"},
                     {"figures", "snapshots"});
  const StudyGeometry geo = study_geometry(cfg);
  const StudySection &s = cfg.study;
  const fs::path checkpoint_file = out / "checkpoint.h5";

  // A resumed run takes its state from the checkpoint (read before anything is written).
  RunState run;
  std::optional<Bed> bed_slot;
  std::optional<Checkpoint> resumed;
  if (opt.resume) {
    resumed.emplace(read_checkpoint(checkpoint_file, cfg, geo));
    run = resumed->run;
    bed_slot = std::move(resumed->bed);
  }
  StudyLog log(out / "log.txt", opt.echo);
  if (opt.resume) {
    std::string before = read_text(out / "log.txt");
    while (!before.empty() && before.back() == '\n')
      before.pop_back();
    if (!before.empty())
      log.record(before);
    log.print("resumed from {} at step {} ({} threads)", checkpoint_file.string(),
              bed_slot->sim.step_count(), omp_get_max_threads());
  } else {
    write_file_atomic(out / "config.resolved.toml", to_toml(cfg));
    log_header(log, cfg, geo);
  }
  log.flush();
  SignalGuard signals;

  std::optional<AngularStress> angular;
  std::optional<FieldGrid> fields;
  const auto make_accumulators = [&] {
    if (cfg.output.angular_stress)
      angular.emplace();
    if (cfg.fields.enabled) {
      FieldGridOptions fo;
      fo.nx = int(cfg.fields.grid[0]);
      fo.ny = int(cfg.fields.grid[1]);
      fo.nz = int(cfg.fields.grid[2]);
      fo.window_radius = cfg.fields.window_d * geo.d;
      fo.far_field_vx = s.U0;
      fields.emplace(geo.box, fo);
    }
  };
  if (resumed && run.phase >= 2) {
    make_accumulators();
    if (angular && resumed->angular)
      angular->restore(*resumed->angular);
    if (fields && resumed->field_sums)
      fields->restore(resumed->field_samples, *resumed->field_sums);
  }
  resumed.reset();

  // Checkpoints and blow-up checks, at the protocol's check points and after every drive step.
  std::int64_t last_checkpoint = bed_slot ? bed_slot->sim.step_count() : 0;
  std::int64_t last_check = last_checkpoint;
  // A scheduled check adds to run.health and logs its warning; the one before a checkpoint
  // only guards it (so that the record does not depend on when checkpoints were written).
  const auto health = [&](const Bed &bed, bool scheduled) {
    if (const auto warning =
            check_sound(bed.sim, cfg.checks, checkpoint_file, scheduled ? &run.health : nullptr)) {
      log.warn(*warning);
      log.flush();
    }
  };
  const auto save = [&](const Bed &bed) {
    health(bed, false);
    const auto t0 = clock_type::now();
    RunState snapshot = run;
    snapshot.wall_before = run.wall_before + seconds_since(t_start);
    write_checkpoint(checkpoint_file, cfg, snapshot, bed, angular ? &*angular : nullptr,
                     fields ? &*fields : nullptr);
    log.print("checkpoint: step {} -> {} ({:.3g} MB, {:.2g} s)", bed.sim.step_count(),
              checkpoint_file.filename().string(),
              double(fs::file_size(checkpoint_file)) / 1048576.0, seconds_since(t0));
    log.flush();
  };
  const auto check_point = [&](Bed &bed) {
    const std::int64_t step = bed.sim.step_count();
    if (check_due(step, last_check, cfg.checks.every)) {
      health(bed, true);
      last_check = step;
    }
    const int sig = pending_signal();
    if (sig != 0 || (cfg.checkpoint.every > 0 && step - last_checkpoint >= cfg.checkpoint.every)) {
      save(bed);
      last_checkpoint = step;
    }
    if (sig != 0) {
      log.print("stopped by {} at step {}; continue with: granlift run CONFIG --out {} --resume",
                signal_name(sig), step, out.string());
      log.flush();
      throw Interrupted(sig);
    }
  };
  const auto attach = [&](Bed &bed) { bed.at_check = [&check_point, &bed] { check_point(bed); }; };
  if (bed_slot)
    attach(*bed_slot);

  try {
    // Steps 1-4.
    if (run.phase == 0) {
      prepare_bed(bed_slot, cfg, geo, log, run.prepare, attach);
      Bed &bed = *bed_slot;
      save_packing(out / "packing.csv", bed, cfg, geo);
      log.print("packing written to {} (+ packing.json, packing.h5)",
                (out / "packing.csv").string());
      run.settled = bed.settled;
      if (s.mode == StudyMode::lid_no_gravity) {
        switch_off_bulk_gravity(bed.sim);
        log.print("gravity off for the bulk and the bottom, on for the lid");
      }
      run.phase = 1;
    }
    Bed &bed = *bed_slot;
    if (run.phase == 1) {
      if (s.mode == StudyMode::lid_no_gravity)
        run.settled = settle(bed, cfg, s.settle_energy, log, "settle without bulk gravity",
                             run.settle_no_gravity)
                          .settled &&
                      run.settled;
      run.measure = measure_bed(bed, cfg, geo);
      log_measure(log, cfg, geo, run.measure, bed.sim.step_count());
      log.flush();
      // Step 5: the drive.
      run.n_drive =
          std::max<std::int64_t>(1, std::llround(s.displacement_D * geo.D / (s.U0 * cfg.dt)));
      run.step0 = bed.sim.step_count();
      run.k = 0;
      start_drive(bed.sim, s.U0);
      make_accumulators();
      run.particle_steps_drive0 = bed.particle_steps;
      run.phase = 2;
    }
    const BedMeasure &m = run.measure;
    std::vector<ForceRow> &rows = run.rows;
    const std::int64_t n_drive = run.n_drive, step0 = run.step0;
    const auto sample_row = [&](std::int64_t k) {
      const auto f = bed.sim.cylinder_force();
      const double t = double(k) * cfg.dt;
      rows.push_back({k, t, s.U0 * t / geo.D, f[0], f[2], f[1], bed.sim.cylinder_contacts()});
    };
    const auto snapshot = [&](std::int64_t k) {
      if (cfg.output.snapshot_every > 0 && k % cfg.output.snapshot_every == 0)
        write_particle_snapshot(out, bed.sim.particles(), k, double(k) * cfg.dt);
    };
    if (run.k == 0 && rows.empty()) {
      sample_row(0);
      snapshot(0);
      log.print("drive: {} steps, bottom{} at U0 = {:g} m/s along +x", n_drive,
                has_lid(s.mode) ? " and lid" : "", s.U0);
    }
    Progress progress(log, "drive", n_drive);
    progress.starting_at(run.k);
    const auto t_drive = clock_type::now();
    const double drive_wall_before = run.drive_wall_before;
    for (std::int64_t k = run.k + 1; k <= n_drive; ++k) {
      const double disp = s.U0 * double(k) * cfg.dt / geo.D;
      const bool field_sample = fields && disp >= s.steady_after_D && k % cfg.fields.every == 0;
      bed.sim.keep_pair_forces(field_sample);
      bed.step();
      if (k % s.sample_every == 0 || k == n_drive)
        sample_row(k);
      if (disp >= s.steady_after_D) {
        if (angular && k % cfg.output.angular_every == 0)
          angular->sample(bed.sim);
        if (field_sample) fields->sample(bed.sim);
      }
      snapshot(k);
      if (k % 500 == 0 || k == n_drive)
        progress.update(k, fmt::format("{:.2f} D, drag {:.4g} N, lift {:.4g} N", disp,
                                       rows.back().drag, rows.back().lift));
      run.k = k;
      run.drive_wall_before = drive_wall_before + seconds_since(t_drive);
      if (k < n_drive)
        bed.check_point();
    }
    run.phase = 3;
    const double drive_wall = drive_wall_before + seconds_since(t_drive);
    const double drive_pps =
        (bed.particle_steps - run.particle_steps_drive0) / std::max(drive_wall, 1e-9);

    // Steady averages (physics.md §4) over the rows at or after steady_after_D.
    std::vector<ForceRow> steady;
    for (const ForceRow &r : rows)
      if (r.displacement >= s.steady_after_D && r.step > 0)
        steady.push_back(r);
    const MeanStd drag = mean_std(steady, [](const ForceRow &r) { return r.drag; });
    const MeanStd lift = mean_std(steady, [](const ForceRow &r) { return r.lift; });
    const MeanStd fy = mean_std(steady, [](const ForceRow &r) { return r.force_y; });
    const MeanStd contacts = mean_std(steady, [](const ForceRow &r) { return double(r.contacts); });
    const double L = geo.Ly, D = geo.D;
    const double drag_scale = m.rho_bulk * kGravity * m.h_tilde * D * L;
    const double buoyancy = m.rho_bulk * kGravity * std::numbers::pi * D * D * L / 4.0;
    const BedMeasure after = measure_bed(bed, cfg, geo);

    const double wall = run.wall_before + seconds_since(t_start);
    nlohmann::json j = {
        {"mode", std::string(mode_name(s.mode))},
        {"D_over_d", s.D_over_d},
        {"h_over_D", m.h / D},
        {"h_tilde_over_D", m.h_tilde / D},
        {"h_tilde_m", m.h_tilde},
        {"surface_z_m", m.surface},
        {"phi_bulk", m.phi_bulk},
        {"phi_bulk_after_drive", after.phi_bulk},
        {"rho_bulk", m.rho_bulk},
        {"lid_load_Pa", m.lid_load},
        {"P0_Pa", m.P0},
        {"inertial_number", m.inertial_number},
        {"drag_N", drag.mean},
        {"drag_std_N", drag.std},
        {"drag_sem_N", drag.sem},
        {"lift_N", lift.mean},
        {"lift_std_N", lift.std},
        {"lift_sem_N", lift.sem},
        {"force_y_N", fy.mean},
        {"contacts_mean", contacts.mean},
        {"Cd", drag.mean / drag_scale},
        {"Cd_std", drag.std / drag_scale},
        {"lift_over_buoyancy", lift.mean / buoyancy},
        {"lift_over_buoyancy_std", lift.std / buoyancy},
        {"lift_over_buoyancy_sem", lift.sem / buoyancy},
        {"Cd_sem", drag.sem / drag_scale},
        {"steady_window_D", s.steady_after_D},
        {"steady_window_end_D", rows.back().displacement},
        {"steady_samples", steady.size()},
        {"particles", bed.sim.particles().size()},
        {"bulk_grains", m.bulk},
        {"bottom_grains", m.bottom},
        {"lid_grains", m.lid},
        {"steps", bed.sim.step_count()},
        {"drive_steps", bed.sim.step_count() - step0},
        {"dt_s", cfg.dt},
        {"wall_s", wall},
        {"drive_wall_s", drive_wall},
        {"particle_steps_per_s", bed.particle_steps / std::max(wall, 1e-9)},
        {"drive_particle_steps_per_s", drive_pps},
        {"threads", omp_get_max_threads()},
        {"cylinder_center_x_m", geo.cx},
        {"cylinder_center_z_m", geo.cz},
        {"cylinder_diameter_m", geo.D},
        {"cylinder_length_m", L},
        {"U0", s.U0},
        {"displacement_D", s.displacement_D},
        {"box_d", s.box_d},
        {"box_over_paper",
         {s.box_d[0] / kPaperBox[0], s.box_d[1] / kPaperBox[1], s.box_d[2] / kPaperBox[2]}},
        {"seed", s.seed},
        {"polydispersity", s.polydispersity},
        {"settled", run.settled},
        {"peak_overlap_d", run.health.peak_overlap},
        {"peak_overlap_step", run.health.peak_step},
        {"max_speed_m_s", run.health.max_speed},
    };

    // Forces.
    std::string csv = "step,time_s,displacement_D,drag_N,lift_N,force_y_N,contacts\n";
    for (const ForceRow &r : rows)
      csv += fmt::format("{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{}\n", r.step, r.time,
                         r.displacement, r.drag, r.lift, r.force_y, r.contacts);
    write_file_atomic(out / "forces.csv", csv);

    // Angular stress (Eq. A4) and the Eq. (4) model from it.
    if (angular && angular->samples() > 0 && m.P0 > 0) {
      angular->write_csv(out / "stress_angular.csv", m.P0);
      const AngularStressResults a = angular->results();
      std::vector<double> sn(a.sigma_n.size());
      for (std::size_t k = 0; k < sn.size(); ++k)
        sn[k] = a.sigma_n[k] / m.P0;
      const std::size_t M = sn.size();
      // θ = 0 and π fall between two bins: the mean of the two around each.
      j["sigma_n_front_over_P0"] = 0.5 * (sn[M - 1] + sn[0]);
      j["sigma_n_rear_over_P0"] = 0.5 * (sn[M / 2 - 1] + sn[M / 2]);
      j["eq4_lift_over_buoyancy"] = eq4_lift_over_buoyancy(a.theta, sn);
      j["angular_samples"] = angular->samples();
      log.print("angular stress: {} samples; sigma_n(0)/P0 = {:.3g}, sigma_n(pi)/P0 = {:.3g}, "
                "Eq. (4) lift/buoyancy = {:.3g}",
                angular->samples(), double(j["sigma_n_front_over_P0"]),
                double(j["sigma_n_rear_over_P0"]), double(j["eq4_lift_over_buoyancy"]));
    }
    if (fields && fields->samples() > 0) {
      fields->write(out / "fields.h5");
      j["fields_samples"] = fields->samples();
      log.print("fields: {} samples on {} x {} x {} points (R = {:g} d) -> fields.h5, "
                "fields.xdmf",
                fields->samples(), cfg.fields.grid[0], cfg.fields.grid[1], cfg.fields.grid[2],
                cfg.fields.window_d);
    }

    log.print("blow-up checks (every {} steps): deepest contact {:.3g} of the smaller diameter at "
              "step {} {}; fastest grain {:.3g} m/s at step {}",
              cfg.checks.every, run.health.peak_overlap, run.health.peak_step,
              run.health.peak_contact, run.health.max_speed, run.health.max_speed_step);
    log.print(
        "steady window {:.3g}-{:.3g} D ({} samples): drag {:.5g} N (std {:.3g}, s.e. {:.2g}), "
        "lift {:.5g} N (std {:.3g}, s.e. {:.2g})",
        s.steady_after_D, rows.back().displacement, steady.size(), drag.mean, drag.std, drag.sem,
        lift.mean, lift.std, lift.sem);
    log.print("Cd = drag / (rho g h~ D L) = {:.4g} (std {:.3g}, s.e. {:.2g}); lift / buoyancy = "
              "{:.4g} (std {:.3g}, s.e. {:.2g}); phi after the drive {:.4f}",
              double(j["Cd"]), double(j["Cd_std"]), double(j["Cd_sem"]),
              double(j["lift_over_buoyancy"]), double(j["lift_over_buoyancy_std"]),
              double(j["lift_over_buoyancy_sem"]), after.phi_bulk);
    log.print("done: {} particles, {} steps ({} in the drive), {}, {:.3g} particle-steps/s "
              "({:.3g} in the drive) on {} threads",
              bed.sim.particles().size(), bed.sim.step_count(), bed.sim.step_count() - step0,
              format_duration(wall), double(j["particle_steps_per_s"]), drive_pps,
              omp_get_max_threads());

    write_file_atomic(out / "summary.json", j.dump(2) + "\n");
    write_particle_csv(out / "final_state.csv", bed.sim.particles());
    if ((bed.sim.step_count()) % cfg.output.series_every != 0)
      bed.series += series_row(bed.sim);
    write_file_atomic(out / "series.csv", bed.series);
    if (!cfg.checkpoint.keep) {
      std::error_code ec;
      fs::remove(checkpoint_file, ec);
    }
    log.print("wrote {}", out.string());
    make_figures(log, cfg, out, opt);
    log.flush();
    return j;
  } catch (const Interrupted &) {
    throw;
  } catch (const std::exception &e) {
    log.record(fmt::format("granlift: study failed: {}", e.what()));
    log.flush();
    throw;
  }
}

int run_study_command(const std::filesystem::path &config, const std::filesystem::path &out_dir,
                      const std::vector<std::string> &overrides, const StudyRunOptions &options) {
  const StudyConfig cfg = load_study_config(config, overrides);
  run_study(cfg, out_dir.empty() ? fs::path("out") : out_dir, options);
  return 0;
}

} // namespace granlift::study
