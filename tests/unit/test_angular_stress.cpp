// Angular stress on the cylinder (paper Eq. A4, physics.md §1 and §4) and the Eq. (4) model
// integral, against closed forms. Tolerances are given with each check.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "granlift/measure/angular_stress.hpp"
#include "granlift/simulation.hpp"
#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kSigma = 8.0 * kPi / 180.0; // ς = 8° (physics.md §4)

// The outward normal and tangent of physics.md §1: n = (-cos θ, 0, -sin θ), t = dn/dθ.
std::array<double, 3> normal(double th) { return {-std::cos(th), 0.0, -std::sin(th)}; }
std::array<double, 3> tangent(double th) { return {std::sin(th), 0.0, -std::cos(th)}; }

TEST(AngularStress, AngleConventionUpstreamIsZeroDownIsHalfPi) {
  // Exact up to atan2's round-off.
  EXPECT_NEAR(AngularStress::angle_of(-1.0, 0.0), 0.0, 1e-15);       // upstream, -x
  EXPECT_NEAR(AngularStress::angle_of(0.0, -1.0), 0.5 * kPi, 1e-15); // below, -z
  EXPECT_NEAR(AngularStress::angle_of(1.0, 0.0), kPi, 1e-15);        // downstream
  EXPECT_NEAR(AngularStress::angle_of(0.0, 1.0), 1.5 * kPi, 1e-15);  // above
  EXPECT_NEAR(AngularStress::angle_of(-1.0, -1e-300), 0.0, 1e-15);
  const double a = AngularStress::angle_of(-1.0, 1e-17); // just above upstream: near 2π
  EXPECT_TRUE(a >= 0.0 && a < 2 * kPi);
}

// One grain pressed on the cylinder from a known side, no gravity: the bin at that angle
// carries the peak, σn > 0 (compression), and the force on the cylinder is the opposite of the
// engine's force on the grain. The cylinder sits 0.3 d from the x = 0 face, so the upstream
// grain is across the periodic boundary (minimum image).
TEST(AngularStress, SingleContactLandsAtItsAngleAcrossThePeriodicFace) {
  const Material mat;
  const double d = mat.diameter, Rc = 2.5 * d;
  const Box box = test::make_box(20 * d, 4 * d, 20 * d);
  struct Case {
    double dx, dz, theta;
  } cases[] = {
      {-1.0, 0.0, 0.0}, {0.0, -1.0, 0.5 * kPi}, {std::sqrt(0.5), std::sqrt(0.5), 1.25 * kPi}};
  for (const Case &c : cases) {
    SimulationSetup s;
    s.box = box;
    s.gravity = {0, 0, 0};
    s.cylinder = Cylinder{0.3 * d, 10 * d, Rc};
    Particles p;
    const double reach = Rc + 0.5 * d - 0.01 * d; // overlap 1 % of d
    test::add_grain(p, 1, {box.wrap(0, 0.3 * d + c.dx * reach), 2 * d, 10 * d + c.dz * reach});
    Simulation sim(s, std::move(p));
    ASSERT_EQ(sim.cylinder_contacts(), 1);
    AngularStress as;
    as.sample(sim);
    const AngularStressResults r = as.results();
    ASSERT_EQ(r.theta.size(), 64u);
    int peak = 0;
    for (int m = 0; m < 64; ++m)
      if (r.sigma_n[m] > r.sigma_n[peak])
        peak = m;
    const double dtheta = 2 * kPi / 64;
    double diff = std::remainder(r.theta[peak] - c.theta, 2 * kPi);
    EXPECT_LE(std::fabs(diff), 0.5 * dtheta + 1e-12) << "theta " << c.theta;
    EXPECT_GT(r.sigma_n[peak], 0.0) << "compression is positive";
    // Sum over the bins = the force on the cylinder (round-off: 1e-12 relative).
    double fx = 0, fz = 0;
    for (int m = 0; m < 64; ++m) {
      fx += r.force_x[m];
      fz += r.force_z[m];
    }
    const auto F = sim.cylinder_force();
    EXPECT_NEAR(fx, F[0], 1e-12 * std::hypot(F[0], F[2]));
    EXPECT_NEAR(fz, F[2], 1e-12 * std::hypot(F[0], F[2]));
    // The grain pushes the cylinder inwards, along -n(θ).
    const auto n = normal(c.theta);
    EXPECT_GT(-(F[0] * n[0] + F[2] * n[2]), 0.0);
  }
}

// A dense, uniformly spaced set of purely normal contacts whose forces sample
// σn(θ) = a + b cos θ over arcs of 2π/N: each contact carries f = -n(θi) σn(θi) L (D/2) 2π/N.
// Eq. A4 then gives, in the dense limit, the Gaussian-smoothed and projected profile
//   σn(θm) = ∫ g(u) σn(θm + u) cos u du = a e^{-ς²/2} + b cos θm (1 + e^{-2ς²})/2,
//   σt_signed(θm) = -∫ g(u) σn(θm + u) sin u du = b sin θm (1 - e^{-2ς²})/2,
// with g the normal density of width ς (the sum over bins of the weight, M/2π w, is g). The
// sums over N = 3600 equally spaced contacts are spectrally accurate for ς = 8° (spacing 0.1°):
// checked to 1e-9 of a + b. The smoothing error against the raw profile itself is
// a (1 - e^{-ς²/2}) = 0.97 % a and b (1 - (1 + e^{-2ς²})/2) = 1.9 % b at ς = 8°.
TEST(AngularStress, RecoversAKnownNormalStressProfile) {
  const double a = 3000.0, b = 1200.0; // [Pa]
  const double L = 0.015, D = 0.005;
  const int N = 3600;
  std::vector<CylinderContact> contacts(N);
  for (int i = 0; i < N; ++i) {
    const double th = (i + 0.37) * 2 * kPi / N; // offset: no contact sits on a bin centre
    const double sn = a + b * std::cos(th);
    const double f = sn * L * 0.5 * D * 2 * kPi / N;
    const auto n = normal(th);
    contacts[i].theta = th;
    for (int k = 0; k < 3; ++k)
      contacts[i].force[k] = -n[k] * f;
  }
  AngularStress as(64, kSigma);
  as.sample(contacts, L, D);
  const AngularStressResults r = as.results();
  const double e1 = std::exp(-0.5 * kSigma * kSigma), e2 = std::exp(-2.0 * kSigma * kSigma);
  double worst_smoothed = 0, worst_raw = 0;
  for (int m = 0; m < 64; ++m) {
    const double th = r.theta[m];
    EXPECT_NEAR(th, (m + 0.5) * 2 * kPi / 64, 1e-15);
    const double smoothed = a * e1 + b * std::cos(th) * 0.5 * (1 + e2);
    const double t_smoothed = b * std::sin(th) * 0.5 * (1 - e2);
    EXPECT_NEAR(r.sigma_n[m], smoothed, 1e-9 * (a + b)) << "bin " << m;
    EXPECT_NEAR(r.sigma_t_signed[m], t_smoothed, 1e-9 * (a + b)) << "bin " << m;
    EXPECT_NEAR(r.sigma_t[m], std::fabs(t_smoothed), 1e-9 * (a + b)) << "bin " << m;
    EXPECT_NEAR(r.sigma_y[m], 0.0, 1e-12 * (a + b));
    worst_smoothed = std::max(worst_smoothed, std::fabs(r.sigma_n[m] - smoothed));
    worst_raw = std::max(worst_raw, std::fabs(r.sigma_n[m] - (a + b * std::cos(th))));
  }
  // The raw profile within the smoothing error (2 % of a + b: a 0.97 %, b 1.9 %).
  EXPECT_LT(worst_raw, 0.02 * (a + b));
  std::printf("[ angular ] sigma_n = a + b cos: worst |recovered - smoothed closed form| = %.2e "
              "(a + b), |recovered - raw| = %.3e (a + b)\n",
              worst_smoothed / (a + b), worst_raw / (a + b));
}

// Σm A (-σn n(θm) + σt_signed t(θm) + σy ŷ) = Σm f(θm) = Σi fi: the bin weights sum to one
// (to ~1e-15), so the integral gives back the summed contact force. Random contacts with
// random 3-D forces, two samples: checked to 1e-12 relative.
TEST(AngularStress, IntegralAroundTheCylinderGivesBackTheSummedForceSynthetic) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double L = 0.012, D = 0.004;
  AngularStress as;
  double total[3] = {0, 0, 0};
  for (int s = 0; s < 2; ++s) {
    std::vector<CylinderContact> c(500);
    for (auto &k : c) {
      k.theta = 10 * u(rng); // any real angle: wrapped
      for (int a = 0; a < 3; ++a) {
        k.force[a] = u(rng) + (a == 2 ? 0.5 : 0.0);
        total[a] += k.force[a] / 2; // averaged over two samples
      }
    }
    as.sample(c, L, D);
  }
  const AngularStressResults r = as.results();
  EXPECT_EQ(r.samples, 2);
  EXPECT_NEAR(r.bin_area, L * D * kPi / 64, 1e-20);
  double F[3] = {0, 0, 0};
  for (int m = 0; m < 64; ++m) {
    const auto n = normal(r.theta[m]), t = tangent(r.theta[m]);
    for (int a = 0; a < 3; ++a)
      F[a] += r.bin_area * (-r.sigma_n[m] * n[a] + r.sigma_t_signed[m] * t[a]);
    F[1] += r.bin_area * r.sigma_y[m];
  }
  const double scale = std::sqrt(total[0] * total[0] + total[1] * total[1] + total[2] * total[2]);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(F[a], total[a], 1e-12 * scale) << "component " << a;
}

// The same with the engine: a loose stack of grains falls onto and around a cylinder (and a
// bottom) under gravity, still moving after 6000 steps (some 35 contacts on the cylinder, all
// around it); at one step, the integral of the angular stress around the cylinder against the
// engine's own cylinder_force(). The brief asks for 1 %; the identity holds to round-off, so
// 1e-10 relative is checked. The cylinder axis is 0.4 d from the periodic x face.
TEST(AngularStress, IntegralAroundTheCylinderGivesBackTheEngineCylinderForce) {
  const Material mat;
  const double d = mat.diameter;
  SimulationSetup s;
  s.box = test::make_box(12 * d, 6 * d, 24 * d);
  s.walls = {PlaneWall{0.0, true}};
  s.cylinder = Cylinder{0.4 * d, 4 * d, 2.5 * d};
  Box region = s.box;
  region.lo[2] = 6.6 * d; // just above the cylinder's top (6.5 d)
  Simulation sim(s, test::random_lattice(region, 700, 11));
  sim.run(6000);
  ASSERT_GE(sim.cylinder_contacts(), 10);
  AngularStress as;
  as.sample(sim);
  const AngularStressResults r = as.results();
  double F[3] = {0, 0, 0};
  for (int m = 0; m < 64; ++m) {
    const auto n = normal(r.theta[m]), t = tangent(r.theta[m]);
    for (int a = 0; a < 3; ++a)
      F[a] += r.bin_area * (-r.sigma_n[m] * n[a] + r.sigma_t_signed[m] * t[a]);
    F[1] += r.bin_area * r.sigma_y[m];
  }
  const auto ref = sim.cylinder_force();
  const double scale = test::norm(ref);
  ASSERT_GT(scale, 0.0);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(F[a], ref[a], 1e-10 * scale) << "component " << a;
  std::printf("[ angular ] engine: %lld cylinder contacts, force (%.6e, %.6e, %.6e) N, "
              "integral (%.6e, %.6e, %.6e) N\n",
              (long long)sim.cylinder_contacts(), ref[0], ref[1], ref[2], F[0], F[1], F[2]);
}

// Averages over samples: two samples, one with twice the force, give 1.5 times the first.
TEST(AngularStress, AveragesOverSamplesAndResets) {
  AngularStress as;
  CylinderContact c;
  c.theta = 1.0;
  c.force[0] = 1.0;
  as.sample(std::span<const CylinderContact>(&c, 1), 0.01, 0.004);
  const auto one = as.results();
  c.force[0] = 2.0;
  as.sample(std::span<const CylinderContact>(&c, 1), 0.01, 0.004);
  const auto two = as.results();
  for (int m = 0; m < 64; ++m)
    EXPECT_NEAR(two.force_x[m], 1.5 * one.force_x[m], 1e-15);
  EXPECT_THROW(as.sample(std::span<const CylinderContact>(&c, 1), 0.02, 0.004), std::logic_error);
  as.reset();
  EXPECT_EQ(as.samples(), 0);
  EXPECT_NO_THROW(as.sample(std::span<const CylinderContact>(&c, 1), 0.02, 0.004));
}

TEST(AngularStress, WritesTheCsvOfSpecFour) {
  AngularStress as;
  CylinderContact c;
  c.theta = 0.3;
  c.force[0] = 1.0; // pushes the upstream face (n = -x) inwards: compression
  as.sample(std::span<const CylinderContact>(&c, 1), 0.01, 0.004);
  const auto dir =
      std::filesystem::temp_directory_path() / ("granlift_angular_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "stress_angular.csv";
  as.write_csv(file, 250.0);
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "theta_rad,sigma_n_Pa,sigma_t_Pa,sigma_n_over_P0");
  const auto r = as.results();
  int rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double v[4];
    char comma;
    ss >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3];
    ASSERT_FALSE(ss.fail()) << line;
    EXPECT_EQ(v[0], r.theta[rows]); // 17 significant digits: exact round trip
    EXPECT_EQ(v[1], r.sigma_n[rows]);
    EXPECT_EQ(v[2], r.sigma_t[rows]);
    EXPECT_NEAR(v[3], r.sigma_n[rows] / 250.0, 1e-15 * std::fabs(v[3]) + 1e-300);
    ++rows;
  }
  EXPECT_EQ(rows, 64);
  EXPECT_THROW(as.write_csv(file, 0.0), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

// Eq. (4): (1/π) ∫ σ̃n sin²θ dθ.
//  - σ̃n = c + s sin θ + q cos 2θ: ∫ sin²θ = π, ∫ sin³θ = 0, ∫ cos 2θ sin²θ = -π/2, so the
//    integral is c - q/2. The midpoint rule on M = 64 bins is exact for trigonometric
//    polynomials of degree < 64: round-off, 1e-12.
//  - σ̃n = exp(cos θ), peaked upstream like the paper's no-gravity profile: ∫ e^{cos θ} sin²θ
//    dθ = 2π I1(1), so the integral is 2 I1(1) = 1.1303182079849700; the midpoint rule
//    converges exponentially for an analytic periodic integrand: 1e-6 (the brief's), met
//    with a margin of many orders.
TEST(AngularStress, EqFourIntegralAgainstAnalyticProfiles) {
  const int M = 64;
  std::vector<double> th(M), s1(M), s2(M);
  const double c = 14.0, s = 3.0, q = 5.0;
  for (int m = 0; m < M; ++m) {
    th[m] = (m + 0.5) * 2 * kPi / M;
    s1[m] = c + s * std::sin(th[m]) + q * std::cos(2 * th[m]);
    s2[m] = std::exp(std::cos(th[m]));
  }
  EXPECT_NEAR(eq4_lift_over_buoyancy(th, s1), c - q / 2, 1e-12);
  const double ref = 2.0 * std::cyl_bessel_i(1.0, 1.0);
  EXPECT_NEAR(ref, 1.1303182079849700, 1e-15);
  EXPECT_NEAR(eq4_lift_over_buoyancy(th, s2), ref, 1e-6);
  // Hydrostatic: σ̃n = 1 gives exactly the buoyancy.
  std::vector<double> ones(M, 1.0);
  EXPECT_NEAR(eq4_lift_over_buoyancy(th, ones), 1.0, 1e-14);
  EXPECT_THROW(eq4_lift_over_buoyancy(th, std::vector<double>(3, 1.0)), std::invalid_argument);
}

} // namespace
} // namespace granlift
