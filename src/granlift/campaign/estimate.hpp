#pragma once
// What a study case will cost before it runs (`granlift campaign --dry-run`, the campaign's
// progress line): its grains and particle-steps from the config, and the engine's rate here
// measured on the bench bed.
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "granlift/io/study_config.hpp"
#include "granlift/study/progress_file.hpp"

namespace granlift::campaign {

struct CaseEstimate {
  double particles = 0;      // bulk (phi = 0.6 up to the target surface), bottom and lid
  double prepare_steps = 0;  // pouring passes and settling, from the protocol's own sizes
  double drive_steps = 0;    // displacement_D D / (U0 dt), exact
  double particle_steps() const { return particles * (prepare_steps + drive_steps); }
};

// Pouring: passes of pour_slab_d with pour_fill, each run for the slab's free fall plus about
// 3,000 steps of landing (the bench bed's three passes took 12,000-14,800 steps); settling
// about 20,000 steps (measured 15,000-27,000), twice in lid_no_gravity.
CaseEstimate estimate_case(const StudyConfig &cfg);

// Particle-steps of case `e` done so far, from the case's progress file (nothing when it has
// none yet): in the drive, the preparation and the drive's share of its exact steps; before it,
// `modeled` (the time in the case at the engine's rate), at most the preparation's estimate.
double progress_particle_steps(const CaseEstimate &e,
                               const std::optional<study::ProgressRecord> &progress,
                               double modeled);

// The campaign's rate of late: particle-steps per second between the oldest progress sample
// at least `window_s` old (or the first) and the newest. A pause (a stopped process, a machine
// busy with other work) thus leaves the time left once it is `window_s` past, instead of
// slowing the estimate for the rest of the session.
class RecentRate {
public:
  explicit RecentRate(double window_s) : window_s_(window_s) {}
  void add(double t_s, double particle_steps);  // t_s nondecreasing
  std::optional<double> rate() const;           // none before the samples span time and work

private:
  double window_s_;
  std::deque<std::pair<double, double>> samples_;  // (t_s, particle_steps)
};

// Particle-steps per second of the engine on `threads` threads here: a few hundred steps of
// the bench bed (made first, once, if the build folder has none).
double measured_rate(int threads);

} // namespace granlift::campaign
