// What the blow-up check stops and what it lets run (Simulation::inspect, check_sound):
//  - the speed limit is what the contact law says it is: a head-on elastic impact at that speed
//    reaches the overlap limit (half the smaller diameter);
//  - a time step five times the stable one (dt = T_Rayleigh, where at most 0.2 T_Rayleigh is
//    stable) on the settled bench bed, checked at every step, is stopped as a blow-up within its
//    first steps; measured: at step 5 the fastest grain is at 1.5 m/s (0.017 m/s at rest) and the
//    deepest contact at 0.09 d, at step 10 grains move at 195 m/s and leave the box;
//  - a healthy dense study whose densest contacts pass 0.1 d (the heaviest lid the study
//    accepts, tests/data/dense_lid_study.toml: 0.13 d measured) runs to the end, with one warning
//    in its log naming the step.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/generic_run.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/study_config.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/run_control.hpp"
#include "granlift/simulation.hpp"
#include "granlift/study/runner.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string &name)
      : path(fs::temp_directory_path() /
             ("granlift_blowup_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(SpeedLimit, AHeadOnElasticImpactAtTheLimitReachesHalfTheDiameter) {
  // The closed form, written out: kn* = 4/3 E* sqrt(R*), E* = E / (2 (1 - nu^2)), R* = d/4,
  // m* = m/2; 1/2 m* v^2 = 2/5 kn* delta^(5/2) at delta = d/2.
  Material mat;
  mat.restitution = 1.0; // no damping: the impact stores all its energy in the spring
  const double d = mat.diameter, m = sphere_mass(d, mat.density);
  const double e_star = mat.young / (2 * (1 - mat.poisson * mat.poisson));
  const double kn = 4.0 / 3.0 * e_star * std::sqrt(d / 4);
  const double delta = kOverlapLimit * d;
  const double v = std::sqrt(0.8 * kn * std::pow(delta, 2.5) / (m / 2));
  EXPECT_NEAR(impact_speed_for_overlap(table_one(mat).grain_grain, m / 2, delta), v, 1e-12 * v);
  EXPECT_NEAR(v, 21.2, 0.1) << "the default grain's limit, as the docs quote it";

  // The impact itself: two grains approaching at v, no gravity; the deepest overlap.
  SimulationSetup s;
  s.box = make_box(0.02, 0.02, 0.02);
  s.material = mat;
  s.gravity = {0, 0, 0};
  s.dt = 2e-8; // the overlap grows by 3e-4 d per step: some 2,600 steps to the turning point
  Particles p;
  const double zero[3] = {0, 0, 0};
  const double a[3] = {0.01 - 0.5 * d - 1e-6, 0.01, 0.01};
  const double b[3] = {0.01 + 0.5 * d + 1e-6, 0.01, 0.01};
  const double va[3] = {0.5 * v, 0, 0}, vb[3] = {-0.5 * v, 0, 0};
  p.push_back(1, a, va, zero, d, mat.density);
  p.push_back(2, b, vb, zero, d, mat.density);
  Simulation sim(s, p);
  double deepest = 0;
  for (int k = 0; k < 6000; ++k) {
    sim.step();
    const Particles &q = sim.particles();
    deepest = std::max(deepest, d - std::fabs(q.x[0] - q.x[1]));
  }
  EXPECT_NEAR(deepest / d, kOverlapLimit, 2e-3);
  // The check's own limit is the same number.
  EXPECT_NEAR(sim.inspect(kOverlapLimit).speed_limit, v, 1e-12 * v);
}

TEST(UnstableTimeStep, FiveTimesTheStableTimeStepIsStoppedAsABlowUpInItsFirstSteps) {
  TempDir dir("unstable");
  write_particle_csv(dir.path / "bed.csv", bench_bed());
  const Material mat;
  const std::string text = R"(
[domain]
x = [0.0, 0.06]
y = [0.0, 0.015]
z = [0.0, 0.08]
[time]
dt = 1e-5
steps = 200
[particles]
file = "bed.csv"
[bottom_wall]
z = 0.0
[checks]
every = 1
)";
  RunConfig cfg = parse_run_config(text, dir.path);
  GenericRunOptions opt;
  opt.echo = false;
  // The stable time step (the default, 0.11 of the Rayleigh time) passes every check.
  cfg.time.steps = 50;
  EXPECT_NO_THROW(run_generic(cfg, dir.path / "stable", opt));
  // Past the config's bound (at most 0.2 of the Rayleigh time), set directly.
  cfg.time.dt = 5 * 0.2 * rayleigh_time(mat);
  cfg.time.steps = 200;
  try {
    run_generic(cfg, dir.path / "unstable", opt);
    FAIL() << "an unstable time step ran to the end";
  } catch (const BlowUp &e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("blow-up at step "), std::string::npos) << what;
    const int step = std::stoi(what.substr(what.find("blow-up at step ") + 16));
    EXPECT_GT(step, 0) << what;
    EXPECT_LE(step, 20) << what;
    EXPECT_NE(what.find("grain "), std::string::npos) << what;
    EXPECT_NE(what.find("is 1 of the Rayleigh time"), std::string::npos) << what;
  }
}

TEST(DenseStudy, ContactsPastATenthOfADiameterRunToTheEndWithOneWarning) {
  TempDir dir("dense");
  const StudyConfig cfg = load_study_config(GRANLIFT_SOURCE_DIR "/tests/data/dense_lid_study.toml");
  ASSERT_EQ(cfg.checks.max_overlap_d, kOverlapLimit);
  ASSERT_EQ(cfg.checks.warn_overlap_d, 0.1);
  study::StudyRunOptions opt;
  opt.echo = false;
  nlohmann::json j;
  ASSERT_NO_THROW(j = study::run_study(cfg, dir.path / "out", opt));
  const double peak = j.at("peak_overlap_d");
  EXPECT_GT(peak, 0.1) << "no longer the dense case this test is about";
  EXPECT_LT(peak, 0.25);
  EXPECT_GT(j.at("peak_overlap_step").get<std::int64_t>(), 0);
  EXPECT_LT(j.at("max_speed_m_s").get<double>(), 2.0);
  const std::string log = read(dir.path / "out" / "log.txt");
  const std::string warning = "a contact overlaps by ";
  const std::size_t at = log.find(warning);
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find(warning, at + 1), std::string::npos) << "warned more than once";
  EXPECT_EQ(log.rfind("warning: step ", at), log.rfind('\n', at) + 1) << log.substr(at - 40, 200);
  EXPECT_NE(log.find("deepest contact"), std::string::npos);
}

} // namespace
} // namespace granlift
