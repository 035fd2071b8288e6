#include "granlift/campaign/estimate.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/study/bed.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::campaign {

CaseEstimate estimate_case(const StudyConfig &cfg) {
  const study::StudyGeometry geo = study::study_geometry(cfg);
  const StudySection &s = cfg.study;
  const double d = geo.d, phi = 0.6;
  const double v_grain =
      std::numbers::pi / 6.0 * d * d * d * s.bulk_sizes().mean_cube();
  const double lattice = std::floor(geo.Lx / d + 1e-9) * std::floor(geo.Ly / d + 1e-9);
  const double bed = geo.Lx * geo.Ly * (geo.target_surface - geo.floor) -
                     geo.Ly * study::disc_area_between(geo.R, geo.cz, geo.floor, geo.target_surface);
  CaseEstimate e;
  e.particles = phi * bed / v_grain + lattice + (has_lid(s.mode) ? lattice : 0.0);
  // Each pass fills a slab of pour_slab_d at pour_fill, which lands as pour_fill / phi of it.
  const double pass_height = s.pour_slab_d * d * s.pour_fill / phi;
  const double passes = std::ceil(std::max(geo.cz - geo.floor, d) / pass_height) +
                        std::ceil(std::max(geo.target_surface - geo.cz, d) / pass_height);
  const double fall = std::sqrt(2.0 * s.pour_slab_d * d / kGravity) / cfg.time.dt;
  const double settles = s.mode == StudyMode::lid_no_gravity ? 2.0 : 1.0;
  e.prepare_steps = passes * (fall + 3000.0) + settles * 20000.0;
  e.drive_steps = std::round(s.displacement_D * geo.D / (s.U0 * cfg.time.dt));
  return e;
}

void RecentRate::add(double t_s, double particle_steps) {
  samples_.emplace_back(t_s, particle_steps);
  while (samples_.size() > 2 && t_s - samples_[1].first >= window_s_)
    samples_.pop_front();
}

std::optional<double> RecentRate::rate() const {
  if (samples_.size() < 2)
    return std::nullopt;
  const double dt = samples_.back().first - samples_.front().first;
  const double work = samples_.back().second - samples_.front().second;
  if (dt <= 0 || work <= 0)
    return std::nullopt;
  return work / dt;
}

double measured_rate(int threads) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(std::max(1, threads));
  Simulation sim = make_bed_benchmark(bench_bed());
  run_benchmark(sim, 20);  // the first steps build the list and warm the caches
  const BenchResult r = run_benchmark(sim, 300);
  omp_set_num_threads(before);
  return r.particle_steps_per_s;
}

double progress_particle_steps(const CaseEstimate &e,
                               const std::optional<study::ProgressRecord> &p, double modeled) {
  const double prepare = e.particles * e.prepare_steps;
  if (p && p->phase == study::kDrivePhase && p->total > 0)
    return prepare +
           e.particles * e.drive_steps * std::min(1.0, double(p->done) / double(p->total));
  return std::min(prepare, modeled);
}

} // namespace granlift::campaign
