// The study protocol's set-up (physics.md §3), on a tiny box: the packing it pours, the lid's
// imposed motion, the bulk-gravity switch of lid_no_gravity, and h~ per mode.
//
// One bed is poured once for the whole suite (box 12 x 6 x 30 d, D/d = 3.3, axis at 2 D,
// surface 4 D above it; about 1,700 grains, a few seconds on one core) and copied per test.
// Measured on one core: 48,000 steps to prepare the bed, the whole suite ~15 s.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "granlift/io/study_config.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/study/bed.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {
namespace {

// lid_density_ratio = 20: a lid load (~390 Pa) comparable to the bed's own weight at the
// bottom (~250 Pa), so that the pressure gradient with gravity is large against the noise.
const char *const kConfig = R"([study]
mode = "lid"
D_over_d = 3.3
box_d = [12, 6, 30]
depth_over_D = 4
axis_height_over_D = 2
lid_density_ratio = 20
U0 = 0.05
displacement_D = 1
steady_after_D = 0.5
seed = 7
[output]
plots = false
)";

StudyConfig config_for(StudyMode mode) {
  const char *name = mode == StudyMode::free_surface ? "free_surface"
                     : mode == StudyMode::lid        ? "lid"
                                                     : "lid_no_gravity";
  return parse_study_config(kConfig, "/tmp", {fmt::format("study.mode=\"{}\"", name)});
}

class StudySetup : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    cfg_ = new StudyConfig(config_for(StudyMode::lid));
    geo_ = new StudyGeometry(study_geometry(*cfg_));
    StudyLog log({}, false);
    bed_ = new Bed(prepare_bed(*cfg_, *geo_, log));
    std::printf("[ study set-up ] %zu particles after %lld steps\n", bed_->sim.particles().size(),
                (long long)bed_->sim.step_count());
  }
  static void TearDownTestSuite() {
    delete bed_;
    delete geo_;
    delete cfg_;
  }
  static StudyConfig *cfg_;
  static StudyGeometry *geo_;
  static Bed *bed_;
};
StudyConfig *StudySetup::cfg_ = nullptr;
StudyGeometry *StudySetup::geo_ = nullptr;
Bed *StudySetup::bed_ = nullptr;

// Solid fraction by point sampling (independent of study/bed.cpp): the fraction of random
// points of the region z in [lo, hi], farther than `clear` from the cylinder axis, that fall
// inside a bulk grain.
double sampled_solid_fraction(const Simulation &sim, const StudyGeometry &geo, double lo, double hi,
                              double clear) {
  const Particles &p = sim.particles();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0, geo.Lx), uy(0, geo.Ly), uz(lo, hi);
  long in = 0, total = 0;
  for (int k = 0; k < 200000; ++k) {
    const double x = ux(rng), y = uy(rng), z = uz(rng);
    const double cx = geo.box.min_image(0, x - geo.cx), cz = z - geo.cz;
    if (cx * cx + cz * cz < clear * clear)
      continue;
    ++total;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.group[i] != kBulk)
        continue;
      const double dx = geo.box.min_image(0, x - p.x[i]), dy = geo.box.min_image(1, y - p.y[i]),
                   dz = z - p.z[i];
      if (dx * dx + dy * dy + dz * dz < p.radius[i] * p.radius[i]) {
        ++in;
        break;
      }
    }
  }
  return double(in) / double(total);
}

TEST_F(StudySetup, PouredPackingHasTheSolidFractionOfARandomPacking) {
  const BedMeasure m = measure_bed(*bed_, *cfg_, *geo_);
  const double d = geo_->d;
  // Away from the rough bottom (4 d), the surface (3 d) and the cylinder (2 d from its wall).
  const double phi =
      sampled_solid_fraction(bed_->sim, *geo_, 4 * d, m.surface - 3 * d, geo_->R + 2 * d);
  std::printf("[ measured ] phi (point sampling) = %.4f, phi_bulk (protocol) = %.4f, surface "
              "%.2f d\n",
              phi, m.phi_bulk, m.surface / d);
  EXPECT_GT(phi, 0.57);
  EXPECT_LT(phi, 0.63);
  EXPECT_GT(m.phi_bulk, 0.57);
  EXPECT_LT(m.phi_bulk, 0.63);
  EXPECT_NEAR(m.phi_bulk, phi, 0.02) << "protocol's slab profile against point sampling";
  // Poured to within d/2 of the target before the lid compressed it.
  EXPECT_NEAR(m.surface, geo_->target_surface, 0.8 * d);
}

TEST_F(StudySetup, NoGrainOverlapsTheCylinderOrLeavesTheBox) {
  const Particles &p = bed_->sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = geo_->box.min_image(0, p.x[i] - geo_->cx), dz = p.z[i] - geo_->cz;
    // A Hertz overlap under ~1 kPa is a fraction of a percent of d.
    EXPECT_GT(std::hypot(dx, dz), geo_->R + p.radius[i] - 0.02 * geo_->d) << "id " << p.id[i];
    EXPECT_GT(p.z[i], 0.0);
    EXPECT_LT(p.z[i], geo_->Lz);
  }
  EXPECT_EQ(bed_->sim.wall_contacts(0), 0) << "a grain slipped through the bottom layer";
}

TEST_F(StudySetup, EffectiveDepthFollowsTheModes) {
  const double d = geo_->d, rho_g = cfg_->material.density;
  const double ratio = cfg_->study.lid_density_ratio;
  const BedMeasure lid = measure_bed(*bed_, config_for(StudyMode::lid), *geo_);
  const BedMeasure nog = measure_bed(*bed_, config_for(StudyMode::lid_no_gravity), *geo_);
  const double rho = lid.rho_bulk;
  // physics.md §3 with a lattice of spacing exactly d: (pi d / 6)(rho*_g / rho).
  const double h_lid = std::numbers::pi * d / 6.0 * ratio * rho_g / rho;
  EXPECT_NEAR(lid.h_tilde, lid.h + h_lid, 1e-9 * h_lid);
  EXPECT_NEAR(nog.h_tilde, h_lid, 1e-9 * h_lid);
  EXPECT_NEAR(lid.P0, rho * kGravity * lid.h_tilde, 1e-9 * lid.P0);
  EXPECT_EQ(lid.lid, std::size_t(12 * 6));
  EXPECT_NEAR(lid.inertial_number, cfg_->study.U0 / geo_->D * d / std::sqrt(lid.P0 / rho_g), 1e-12);
}

TEST(StudySetupFreeSurface, NoLidAndTheDepthIsTheSurfaceHeight) {
  StudyConfig cfg = parse_study_config(kConfig, "/tmp",
                                       {"study.mode=\"free_surface\"", "study.box_d=[8, 4, 16]",
                                        "study.depth_over_D=1", "study.axis_height_over_D=1.5"});
  const StudyGeometry geo = study_geometry(cfg);
  StudyLog log({}, false);
  Bed bed = prepare_bed(cfg, geo, log);
  const BedMeasure m = measure_bed(bed, cfg, geo);
  EXPECT_EQ(m.lid, 0u);
  EXPECT_DOUBLE_EQ(m.h_tilde, m.h);
  EXPECT_NEAR(m.h, geo.D, 0.6 * geo.d);
  EXPECT_TRUE(bed.sim.setup().cylinder.has_value());
  for (const Group &g : bed.sim.setup().groups)
    EXPECT_TRUE(g.gravity);
}

// The experiment's beads (530 +- 30 um: a normal of s = 0.0566 d cut at 2 s): the poured bulk
// grains have the law's mean and spread (to 5 standard errors), and the bed the solid fraction
// of a random packing of nearly equal spheres.
TEST(StudySetupSizes, PouredBedOfTheExperimentsBeadsHasTheirSizesAndARandomPacking) {
  StudyConfig cfg = parse_study_config(
      kConfig, "/tmp",
      {"study.mode=\"free_surface\"", "study.box_d=[12, 6, 24]", "study.depth_over_D=2",
       "study.axis_height_over_D=1.5", "study.size_distribution=\"truncated_normal\"",
       "study.size_std=0.0566"});
  const StudyGeometry geo = study_geometry(cfg);
  StudyLog log({}, false);
  Bed bed = prepare_bed(cfg, geo, log);
  const Particles &p = bed.sim.particles();
  const SizeDistribution law = cfg.study.bulk_sizes();
  double n = 0, sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] == kBulk) {
      const double x = 2 * p.radius[i] / geo.d;
      n += 1, sum += x, sum2 += x * x;
      EXPECT_GE(x, law.smallest());
      EXPECT_LE(x, law.largest());
    }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double law_sd = std::sqrt(law.variance());
  std::printf("[ measured ] %.0f bulk grains: d_i/d mean %.4f, std %.4f (law: 1, %.4f)\n", n,
              mean, sd, law_sd);
  EXPECT_GT(n, 500);
  EXPECT_NEAR(mean, 1.0, 5 * law_sd / std::sqrt(n));
  EXPECT_NEAR(sd, law_sd, 5 * law_sd / std::sqrt(2 * n));
  const BedMeasure m = measure_bed(bed, cfg, geo);
  std::printf("[ measured ] phi_bulk = %.4f\n", m.phi_bulk);
  EXPECT_GT(m.phi_bulk, 0.57);
  EXPECT_LT(m.phi_bulk, 0.63);
}

// A pouring pass's random insertion at the pour's fill (0.3, near where random sequential
// insertion jams, so that most tries are rejected, the large grains' more often) gives grains of
// the law's sizes: the mean and spread of 3,400 grains within 4 standard errors of the law's.
// Drawn anew for every try, the sizes had a mean of 0.989 d (13 standard errors low).
TEST(StudySetupSizes, InsertionAtThePoursFillKeepsTheLawsSizes) {
  const StudyConfig cfg = parse_study_config(
      kConfig, "/tmp",
      {"study.mode=\"free_surface\"", "study.box_d=[20, 10, 40]", "study.depth_over_D=2",
       "study.axis_height_over_D=1.5", "study.size_distribution=\"truncated_normal\"",
       "study.size_std=0.0566"});
  const StudyGeometry geo = study_geometry(cfg);
  Bed bed = make_bottom(cfg, geo);
  const double d = geo.d, z_lo = geo.floor + 2 * d, z_hi = z_lo + 30 * d;
  const SizeDistribution law = cfg.study.bulk_sizes();
  const double grain = std::numbers::pi / 6 * d * d * d * law.mean_cube();
  const auto wanted = std::size_t(cfg.study.pour_fill * geo.Lx * geo.Ly * (z_hi - z_lo) / grain);
  const Particles p = random_grains(bed, cfg, geo, z_lo, z_hi, wanted);
  ASSERT_EQ(p.size(), wanted) << "the slab takes all of them at this fill";
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = 2 * p.radius[i] / d;
    sum += x, sum2 += x * x;
  }
  const double n = double(p.size()), mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double law_sd = std::sqrt(law.variance());
  std::printf("[ measured ] %.0f grains inserted: d_i/d mean %.4f, std %.4f (law: 1, %.4f)\n", n,
              mean, sd, law_sd);
  EXPECT_NEAR(mean, 1.0, 4 * law_sd / std::sqrt(n));
  EXPECT_NEAR(sd, law_sd, 4 * law_sd / std::sqrt(2 * n));
}

// A small free-surface bed poured with the study's `--set` overrides `extra`: its phi_bulk and
// grain count; the material is checked restored (friction and rolling friction) after the pour.
struct Poured {
  double phi;
  std::size_t grains;
};
Poured pour_small_bed(const std::vector<std::string> &extra) {
  std::vector<std::string> set = {"study.mode=\"free_surface\"", "study.box_d=[12, 6, 24]",
                                  "study.depth_over_D=2", "study.axis_height_over_D=1.5"};
  set.insert(set.end(), extra.begin(), extra.end());
  const StudyConfig cfg = parse_study_config(kConfig, "/tmp", set);
  const StudyGeometry geo = study_geometry(cfg);
  StudyLog log({}, false);
  Bed bed = prepare_bed(cfg, geo, log);
  EXPECT_EQ(bed.sim.setup().material, cfg.material) << "restored after the pour";
  return {measure_bed(bed, cfg, geo).phi_bulk, bed.sim.particles().size()};
}
// The paper's model's, poured once for the tests below.
const Poured &paper_pour() {
  static const Poured p = pour_small_bed({});
  return p;
}

// Packing control: poured without friction, then restored to the material's (before the
// settling), the bed is denser than poured with it: near random close packing (0.64; a box
// 6 d wide lets a frictionless pour order a little beyond it) against a loose random packing
// (random loose packing of frictional spheres: 0.55).
TEST(StudySetupPacking, PouringWithoutFrictionGivesADenserBed) {
  const double loose = paper_pour().phi, dense = pour_small_bed({"study.pour_friction=0"}).phi;
  std::printf("[ measured ] phi_bulk poured with mu = 0.5: %.4f, with mu = 0: %.4f\n", loose,
              dense);
  EXPECT_GT(loose, 0.55);
  EXPECT_LT(loose, 0.63);
  EXPECT_GT(dense, 0.62);
  EXPECT_LT(dense, 0.68);
  EXPECT_GT(dense - loose, 0.02);
}

// A rolling resistance in the pour (mu_r = 0.2) leaves the bed looser than the paper's model
// (the grains stop rolling into the gaps beneath them); study.pour_rolling_friction = 0 pours
// it as the paper's model does (the same grains) and the material's mu_r is restored for the
// rest.
TEST(StudySetupPacking, RollingResistanceInThePourGivesALooserBedUnlessPouredWithout) {
  const Poured rolling = pour_small_bed({"material.rolling_friction=0.2"});
  const Poured without =
      pour_small_bed({"material.rolling_friction=0.2", "study.pour_rolling_friction=0"});
  std::printf("[ measured ] phi_bulk poured: paper's model %.4f, mu_r = 0.2 %.4f, mu_r = 0.2 "
              "poured without it %.4f\n",
              paper_pour().phi, rolling.phi, without.phi);
  EXPECT_LT(rolling.phi, paper_pour().phi - 0.01);
  EXPECT_EQ(without.grains, paper_pour().grains) << "the same pour: the same grains";
}

TEST_F(StudySetup, LidAndBottomKeepTheirImposedVelocity) {
  Bed bed = *bed_;
  const double U0 = cfg_->study.U0;
  start_drive(bed.sim, U0);
  double lid_vz_max = 0;
  for (int block = 0; block < 20; ++block) {
    bed.run(100);
    const Particles &p = bed.sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.group[i] == kBulk)
        continue;
      ASSERT_EQ(p.vx[i], U0) << "id " << p.id[i];
      ASSERT_EQ(p.vy[i], 0.0) << "id " << p.id[i];
      ASSERT_EQ(p.wx[i], 0.0);
      ASSERT_EQ(p.wy[i], 0.0);
      ASSERT_EQ(p.wz[i], 0.0);
      if (p.group[i] == kBottom)
        ASSERT_EQ(p.vz[i], 0.0);
      else
        lid_vz_max = std::max(lid_vz_max, std::fabs(p.vz[i]));
    }
  }
  // The lid is free along z: the sheared bed moves it.
  EXPECT_GT(lid_vz_max, 0.0);
  // And the bulk is entrained: its mean x velocity is a good part of U0 after 0.02 s.
  double vsum = 0;
  std::size_t n = 0;
  const Particles &p = bed.sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] == kBulk)
      vsum += p.vx[i], ++n;
  std::printf("[ measured ] mean bulk vx after 2000 steps = %.3g U0, max |lid vz| = %.3g m/s\n",
              vsum / double(n) / U0, lid_vz_max);
  EXPECT_GT(vsum / double(n), 0.3 * U0);
}

// Static balance: the grains' weight (bulk only where it has gravity) plus the lid's is carried
// by the bottom layer and the cylinder. Forces on the bottom spheres come from their contacts
// (their own gravity is left out).
struct Load {
  double lid_weight = 0, bulk_weight = 0, carried = 0;
};
Load load_of(const Simulation &sim) {
  const Particles &p = sim.particles();
  Load l;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double w = kGravity / p.inv_mass[i];
    if (p.group[i] == kLid)
      l.lid_weight += w;
    if (p.group[i] == kBulk)
      l.bulk_weight += w;
    if (p.group[i] == kBottom)
      l.carried -= p.fz[i] + (sim.setup().groups[kBottom].gravity ? w : 0.0);
  }
  l.carried -= sim.cylinder_force()[2];
  return l;
}

// Horizontal averages (all x and y) of sigma_zz and of P = tr sigma / 3 from the coarse-grained
// fields (measure/coarse_grain.hpp, window R = d), over `samples` states 100 steps apart, at the
// grid rows nearest to z1 and z2. In static equilibrium of a periodic bed the plane average of
// sigma_zz above the cylinder is exactly the weight above per area: lid load + rho g (h - z)
// with gravity in the bulk, the lid load alone without.
struct Levels {
  double szz[2] = {0, 0}, p[2] = {0, 0};
};
Levels stress_levels(Bed &bed, const StudyGeometry &geo, double z1, double z2, int samples,
                     int every = 100) {
  FieldGridOptions o;
  o.nx = int(std::lround(geo.Lx / geo.d));
  o.ny = int(std::lround(geo.Ly / geo.d));
  o.nz = int(std::lround(geo.Lz / (0.5 * geo.d)));
  o.window_radius = geo.d;
  FieldGrid grid(geo.box, o);
  for (int k = 0; k < samples; ++k) {
    bed.run(every - 1);
    bed.sim.keep_pair_forces(true);  // the sampled step keeps its pair forces
    bed.step();
    bed.sim.keep_pair_forces(false);
    grid.sample(bed.sim);
  }
  const FieldResults r = grid.results();
  Levels lv;
  const double zs[2] = {z1, z2};
  for (int level = 0; level < 2; ++level) {
    // The rows within d/2 of the level (a linear profile averages to its value there).
    int n = 0;
    for (int c = 0; c < r.nz; ++c) {
      if (std::fabs(r.z[c] - zs[level]) > 0.5 * geo.d + 1e-12)
        continue;
      for (int a = 0; a < r.nx; ++a)
        for (int b = 0; b < r.ny; ++b, ++n) {
          lv.szz[level] += r.stress[6 * r.index(a, b, c) + 2];
          lv.p[level] += r.pressure[r.index(a, b, c)];
        }
    }
    lv.szz[level] /= n;
    lv.p[level] /= n;
  }
  return lv;
}

TEST_F(StudySetup, WithoutBulkGravityThePressureHasNoVerticalGradient) {
  const StudyConfig cfg = config_for(StudyMode::lid_no_gravity);
  const double d = geo_->d;
  const BedMeasure m = measure_bed(*bed_, cfg, *geo_);
  // Two levels above the cylinder, clear of its wall and of the surface by the window and more.
  const double z1 = geo_->cz + geo_->R + 2.0 * d, z2 = m.surface - 3.0 * d;
  ASSERT_GT(z2 - z1, 3 * d);
  const double weight_step = m.rho_bulk * kGravity * (z2 - z1);

  // Reference: the same bed with gravity everywhere (lid mode).
  Bed with = *bed_;
  const Load lw = load_of(with.sim);
  const Levels g = stress_levels(with, *geo_, z1, z2, 20);

  Bed without = *bed_;
  switch_off_bulk_gravity(without.sim);
  EXPECT_FALSE(without.sim.setup().groups[kBulk].gravity);
  EXPECT_FALSE(without.sim.setup().groups[kBottom].gravity);
  EXPECT_TRUE(without.sim.setup().groups[kLid].gravity);
  StudyLog log({}, false);
  const SettleResult s = settle(without, cfg, cfg.study.settle_energy, log, "settle");
  EXPECT_TRUE(s.settled);
  const Load ln = load_of(without.sim);
  const Levels n = stress_levels(without, *geo_, z1, z2, 20);

  std::printf("[ measured ] levels z1 = %.2f d, z2 = %.2f d; rho g (z2 - z1) = %.4g Pa, lid load "
              "%.4g Pa\n",
              z1 / d, z2 / d, weight_step, m.lid_load);
  std::printf("[ measured ] with gravity: carried %.5g N = lid %.5g + bulk %.5g N; sigma_zz %.4g "
              "/ %.4g Pa, P %.4g / %.4g Pa\n",
              lw.carried, lw.lid_weight, lw.bulk_weight, g.szz[0], g.szz[1], g.p[0], g.p[1]);
  std::printf("[ measured ] without bulk gravity (settled in %lld steps): carried %.5g N, lid "
              "%.5g N; sigma_zz %.4g / %.4g Pa, P %.4g / %.4g Pa\n",
              (long long)s.steps, ln.carried, ln.lid_weight, n.szz[0], n.szz[1], n.p[0], n.p[1]);
  // The supports carry everything with gravity, only the lid without.
  EXPECT_NEAR(lw.carried, lw.lid_weight + lw.bulk_weight, 0.02 * (lw.lid_weight + lw.bulk_weight));
  EXPECT_NEAR(ln.carried, ln.lid_weight, 0.02 * ln.lid_weight);
  // sigma_zz: the hydrostatic step with gravity, none without; above the cylinder it is the
  // lid load (plus the grains above) in both.
  EXPECT_NEAR(g.szz[0] - g.szz[1], weight_step, 0.25 * weight_step);
  EXPECT_NEAR(n.szz[0] - n.szz[1], 0.0, 0.15 * weight_step);
  EXPECT_NEAR(n.szz[1], m.lid_load, 0.1 * m.lid_load);
  EXPECT_NEAR(g.szz[1], m.lid_load + m.rho_bulk * kGravity * (m.surface - z2), 0.1 * m.lid_load);
  // The pressure: a gradient with gravity (P = (1 + 2K) sigma_zz / 3), far less without. Less
  // strict than sigma_zz: equilibrium fixes the plane average of sigma_zz, but the horizontal
  // stresses of a static frictional packing keep part of what the pouring under gravity locked
  // in (measured: 4 Pa and 31 Pa of difference without gravity against 115 Pa and 143 Pa with
  // it, for two beds of this suite).
  EXPECT_GT(g.p[0] - g.p[1], 0.4 * weight_step);
  EXPECT_LT(std::fabs(n.p[0] - n.p[1]), 0.4 * (g.p[0] - g.p[1]));
}

} // namespace
} // namespace granlift::study
