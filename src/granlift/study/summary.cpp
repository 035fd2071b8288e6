#include "granlift/study/summary.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "granlift/core/material.hpp"

namespace granlift::study {

namespace {

using json = nlohmann::json;
using In = SummaryInputs;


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
  if (rows.size() < 2 * kBlocks) {
    r.sem = rows.size() > 1 ? r.std / std::sqrt(double(rows.size())) : 0.0;
    return r;
  }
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
  return r;
}

// The scales of Cd and lift / buoyancy: rho g h~ D L and rho g pi D^2 L / 4.
double drag_scale(const BedMeasure &m, const StudyGeometry &geo) {
  return m.rho_bulk * kGravity * m.h_tilde * geo.D * geo.Ly;
}

double buoyancy(const BedMeasure &m, const StudyGeometry &geo) {
  return m.rho_bulk * kGravity * std::numbers::pi * geo.D * geo.D * geo.Ly / 4.0;
}

double Cd_of(const In &in, double drag) { return drag / drag_scale(in.bed, in.geo); }
double lift_of(const In &in, double lift) { return lift / buoyancy(in.bed, in.geo); }

template <class F> std::function<json(const In &)> angular(F &&f) {
  return [f](const In &in) { return in.angular ? json(f(*in.angular)) : json(); };
}

} // namespace

SteadyStats steady_stats(const ForceRows &rows, double steady_after_D) {
  std::vector<ForceRow> steady;
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (rows.displacement[k] >= steady_after_D && rows.step[k] > 0)
      steady.push_back(rows[k]);
  return {mean_std(steady, [](const ForceRow &r) { return r.drag; }),
          mean_std(steady, [](const ForceRow &r) { return r.lift; }),
          mean_std(steady, [](const ForceRow &r) { return r.force_y; }),
          mean_std(steady, [](const ForceRow &r) { return double(r.contacts); }), steady.size()};
}

const std::vector<SummaryKey> &summary_keys() {
  static const std::vector<SummaryKey> k = {
      // The bed and its scales.
      {"mode", "", "free_surface, lid or lid_no_gravity",
       [](const In &in) { return std::string(mode_name(in.cfg.study.mode)); }},
      {"D_over_d", "", "cylinder over grain diameter", [](const In &in) { return in.cfg.study.D_over_d; }},
      {"h_over_D", "", "measured depth of the axis below the free surface, over D",
       [](const In &in) { return in.bed.h / in.geo.D; }},
      {"h_tilde_over_D", "", "effective depth h~ (with the lid's weight) over D",
       [](const In &in) { return in.bed.h_tilde / in.geo.D; }},
      {"h_tilde_m", "m", "effective depth h~", [](const In &in) { return in.bed.h_tilde; }},
      {"surface_z_m", "m", "height of the bed's free surface", [](const In &in) { return in.bed.surface; }},
      {"phi_bulk", "", "bulk solid fraction before the drive", [](const In &in) { return in.bed.phi_bulk; }},
      {"phi_bulk_after_drive", "", "bulk solid fraction after the drive",
       [](const In &in) { return in.after.phi_bulk; }},
      {"rho_bulk", "kg/m^3", "bulk density rho = phi rho_g", [](const In &in) { return in.bed.rho_bulk; }},
      {"lid_load_Pa", "Pa", "the lid's weight per area", [](const In &in) { return in.bed.lid_load; }},
      {"P0_Pa", "Pa", "P0 = rho g h~", [](const In &in) { return in.bed.P0; }},
      {"inertial_number", "", "I = (U0 / D) d / sqrt(P0 / rho_g)",
       [](const In &in) { return in.bed.inertial_number; }},
      // The steady forces over the window.
      {"drag_N", "N", "mean drag over the steady window", [](const In &in) { return in.steady.drag.mean; }},
      {"drag_std_N", "N", "its standard deviation", [](const In &in) { return in.steady.drag.std; }},
      {"drag_sem_N", "N", "its standard error (10 block means)",
       [](const In &in) { return in.steady.drag.sem; }},
      {"lift_N", "N", "mean lift over the steady window", [](const In &in) { return in.steady.lift.mean; }},
      {"lift_std_N", "N", "its standard deviation", [](const In &in) { return in.steady.lift.std; }},
      {"lift_sem_N", "N", "its standard error (10 block means)",
       [](const In &in) { return in.steady.lift.sem; }},
      {"force_y_N", "N", "mean force along the axis (about 0)",
       [](const In &in) { return in.steady.force_y.mean; }},
      {"contacts_mean", "", "mean number of grains touching the cylinder",
       [](const In &in) { return in.steady.contacts.mean; }},
      {"Cd", "", "drag / (rho g h~ D L)", [](const In &in) { return Cd_of(in, in.steady.drag.mean); }},
      {"Cd_std", "", "its standard deviation", [](const In &in) { return Cd_of(in, in.steady.drag.std); }},
      {"Cd_sem", "", "its standard error", [](const In &in) { return Cd_of(in, in.steady.drag.sem); }},
      {"lift_over_buoyancy", "", "lift / (rho g pi D^2 L / 4)",
       [](const In &in) { return lift_of(in, in.steady.lift.mean); }},
      {"lift_over_buoyancy_std", "", "its standard deviation",
       [](const In &in) { return lift_of(in, in.steady.lift.std); }},
      {"lift_over_buoyancy_sem", "", "its standard error",
       [](const In &in) { return lift_of(in, in.steady.lift.sem); }},
      {"steady_window_D", "D", "start of the steady window (displacement)",
       [](const In &in) { return in.cfg.study.steady_after_D; }},
      {"steady_window_end_D", "D", "its end", [](const In &in) { return in.steady_end_D; }},
      {"steady_samples", "", "force samples in the window", [](const In &in) { return in.steady.samples; }},
      // The angular stress (Eq. A4) and Eq. (4), when sampled.
      {"sigma_n_front_over_P0", "", "normal stress on the cylinder at theta = 0 (its front), over P0",
       angular([](const AngularSummary &a) { return a.front; })},
      {"sigma_n_rear_over_P0", "", "normal stress at theta = pi (its rear), over P0",
       angular([](const AngularSummary &a) { return a.rear; })},
      {"eq4_lift_over_buoyancy", "",
       "Eq. (4)'s lift / buoyancy from this run's sigma_n / P0 (meaningful in lid_no_gravity)",
       angular([](const AngularSummary &a) { return a.eq4; })},
      {"angular_samples", "", "samples of the angular stress",
       angular([](const AngularSummary &a) { return a.samples; })},
      {"fields_samples", "", "samples of the coarse-grained fields",
       [](const In &in) { return in.fields_samples ? json(*in.fields_samples) : json(); }},
      // The run: sizes, times, set-up, the blow-up checks' findings.
      {"particles", "", "grains of every group", [](const In &in) { return in.particles; }},
      {"bulk_grains", "", "grains of the bed", [](const In &in) { return in.bed.bulk; }},
      {"bottom_grains", "", "grains of the rough bottom", [](const In &in) { return in.bed.bottom; }},
      {"lid_grains", "", "grains of the lid", [](const In &in) { return in.bed.lid; }},
      {"steps", "", "steps of the whole run", [](const In &in) { return in.steps; }},
      {"drive_steps", "", "steps of the drive", [](const In &in) { return in.drive_steps; }},
      {"dt_s", "s", "time step", [](const In &in) { return in.cfg.time.dt; }},
      {"wall_s", "s", "wall time of the whole run (over its resumes)", [](const In &in) { return in.wall; }},
      {"drive_wall_s", "s", "wall time of the drive", [](const In &in) { return in.drive_wall; }},
      {"particle_steps_per_s", "1/s", "particle-steps per second over the run",
       [](const In &in) { return in.particle_steps / std::max(in.wall, 1e-9); }},
      {"drive_particle_steps_per_s", "1/s", "particle-steps per second in the drive",
       [](const In &in) { return in.drive_particle_steps_per_s; }},
      {"threads", "", "OpenMP threads (per rank)", [](const In &in) { return in.threads; }},
      {"ranks", "", "MPI ranks the box was cut over (1: one process)", [](const In &in) { return in.ranks; }},
      {"cylinder_center_x_m", "m", "axis position x", [](const In &in) { return in.geo.cx; }},
      {"cylinder_center_z_m", "m", "axis position z", [](const In &in) { return in.geo.cz; }},
      {"cylinder_diameter_m", "m", "cylinder diameter D", [](const In &in) { return in.geo.D; }},
      {"cylinder_length_m", "m", "cylinder length L (the box's y)", [](const In &in) { return in.geo.Ly; }},
      {"U0", "m/s", "drive speed", [](const In &in) { return in.cfg.study.U0; }},
      {"displacement_D", "D", "length of the drive", [](const In &in) { return in.cfg.study.displacement_D; }},
      {"box_d", "d", "the box [Lx, Ly, Lz]", [](const In &in) { return in.cfg.study.box_d; }},
      {"box_over_paper", "", "the box over the paper's 140 x 10 x 120 d",
       [](const In &in) {
         const auto &b = in.cfg.study.box_d;
         return json{b[0] / kPaperBox[0], b[1] / kPaperBox[1], b[2] / kPaperBox[2]};
       }},
      {"seed", "", "the grains' random seed", [](const In &in) { return in.cfg.study.seed; }},
      {"size_distribution", "", "law of the bulk diameters (uniform or truncated_normal)",
       [](const In &in) { return in.cfg.study.size_distribution == SizeLaw::uniform ? "uniform" : "truncated_normal"; }},
      {"polydispersity", "", "uniform: grain diameters in d (1 +- this)",
       [](const In &in) { return in.cfg.study.polydispersity; }},
      {"size_std", "", "truncated_normal: standard deviation of d_i / d before the cut",
       [](const In &in) { return in.cfg.study.size_std; }},
      {"size_cut", "", "truncated_normal: the cut, in size_std",
       [](const In &in) { return in.cfg.study.size_cut; }},
      {"grain_size_std", "", "standard deviation of d_i / d of the law (closed form)",
       [](const In &in) { return std::sqrt(in.cfg.study.bulk_sizes().variance()); }},
      {"settled", "", "whether the bed came to rest before the drive", [](const In &in) { return in.settled; }},
      {"peak_overlap_d", "smaller d", "deepest contact the blow-up checks saw",
       [](const In &in) { return in.health.peak_overlap; }},
      {"peak_overlap_step", "", "its step", [](const In &in) { return in.health.peak_step; }},
      {"max_speed_m_s", "m/s", "fastest grain the checks saw", [](const In &in) { return in.health.max_speed; }},
  };
  return k;
}

json summary_json(const SummaryInputs &in) {
  json j = json::object();
  for (const SummaryKey &k : summary_keys())
    if (json v = k.value(in); !v.is_null())
      j[std::string(k.key)] = std::move(v);
  return j;
}

std::string summary_keys_markdown() {
  std::string out = "| key | meaning | unit |\n|---|---|---|\n";
  for (const SummaryKey &k : summary_keys())
    out += fmt::format("| `{}` | {} | {} |\n", k.key, k.doc, k.unit);
  return out;
}

} // namespace granlift::study
