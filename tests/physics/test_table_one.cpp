// Table I (physics.md §2, physics.md §6 row "Table I"): the eight contact coefficients derived from
// (E, nu, e, mu, d, rho_g) reproduce the printed table to its printed digits, and agree with
// the column formulas of physics.md §2.3 and the Hertz identity kn* = (4/3) E* sqrt(R*).
#include <cmath>

#include <gtest/gtest.h>

#include "granlift/core/material.hpp"
#include "physics_util.hpp"

namespace granlift {
namespace {

using namespace granlift::physics;

// x rounded to `digits` significant digits.
double round_significant(double x, int digits) {
  const double p = std::floor(std::log10(std::fabs(x)));
  const double scale = std::pow(10.0, p - digits + 1);
  return std::round(x / scale) * scale;
}

// Compares after rounding to the printed significant digits (physics.md §6: "to the printed
// digits"); the tiny margin only absorbs the binary representation of the printed value.
void expect_printed(double value, double printed, int digits, const char *what) {
  EXPECT_NEAR(round_significant(value, digits), printed, 1e-9 * std::fabs(printed))
      << what << " = " << value << ", printed " << printed;
}

// physics.md §2 Table I, grain-grain column: 81e3, 86e3, 0.15, 0.13 (two significant digits each).
TEST(TableOne, GrainGrainColumnToPrintedDigits) {
  const TableI t = table_one(Material{});
  expect_printed(t.grain_grain.kn_star, 81e3, 2, "kn* grain-grain");
  expect_printed(t.grain_grain.kt_star, 86e3, 2, "kt* grain-grain");
  expect_printed(t.grain_grain.gn_star, 0.15, 2, "gn* grain-grain");
  expect_printed(t.grain_grain.gt_star, 0.13, 2, "gt* grain-grain");
  EXPECT_EQ(t.grain_grain.mu, 0.5);
}

// physics.md §2 Table I, grain-cylinder (sphere-plane) column: 114e3, 122e3 (three significant
// digits), 0.26, 0.21 (two).
TEST(TableOne, GrainWallColumnToPrintedDigits) {
  const TableI t = table_one(Material{});
  expect_printed(t.grain_wall.kn_star, 114e3, 3, "kn* grain-wall");
  expect_printed(t.grain_wall.kt_star, 122e3, 3, "kt* grain-wall");
  expect_printed(t.grain_wall.gn_star, 0.26, 2, "gn* grain-wall");
  expect_printed(t.grain_wall.gt_star, 0.21, 2, "gt* grain-wall");
  EXPECT_EQ(t.grain_wall.mu, 0.5);
}

// physics.md §2 column formulas, written out here, for the standard material and for materials with
// every input changed (the coefficients must be derived, never typed in). Exact up to
// round-off: relative 1e-12.
TEST(TableOne, MatchesSpecColumnFormulasForAnyMaterial) {
  Material changed;
  changed.diameter = 2.0e-3;
  changed.density = 1200.0;
  changed.young = 3e7;
  changed.poisson = 0.3;
  changed.restitution = 0.8;
  changed.friction = 0.3;
  for (const Material &mat : {Material{}, changed}) {
    const double d = mat.diameter, nu = mat.poisson, E = mat.young;
    const double m = mat.density * std::numbers::pi * d * d * d / 6.0;
    const double beta = ref_beta(mat.restitution);
    const double kn_gg = E / (3.0 * (1.0 - nu * nu)) * std::sqrt(d);
    const double kn_gw = 2.0 * E / (3.0 * (1.0 - nu * nu)) * std::sqrt(d / 2.0);
    const double kt_gg = 3.0 * (1.0 - nu) / (2.0 - nu) * kn_gg;
    const double kt_gw = 3.0 * (1.0 - nu) / (2.0 - nu) * kn_gw;
    const double gn_gg = -std::sqrt(5.0 / 2.0) * beta * std::sqrt(m * kn_gg);
    const double gn_gw = -std::sqrt(5.0) * beta * std::sqrt(m * kn_gw);
    const double gt_gg = -std::sqrt(5.0 / 3.0) * beta * std::sqrt(m * kt_gg);
    const double gt_gw = -std::sqrt(10.0 / 3.0) * beta * std::sqrt(m * kt_gw);

    const TableI t = table_one(mat);
    constexpr double rel = 1e-12;
    EXPECT_NEAR(t.grain_grain.kn_star, kn_gg, rel * kn_gg);
    EXPECT_NEAR(t.grain_grain.kt_star, kt_gg, rel * kt_gg);
    EXPECT_NEAR(t.grain_grain.gn_star, gn_gg, rel * gn_gg);
    EXPECT_NEAR(t.grain_grain.gt_star, gt_gg, rel * gt_gg);
    EXPECT_NEAR(t.grain_wall.kn_star, kn_gw, rel * kn_gw);
    EXPECT_NEAR(t.grain_wall.kt_star, kt_gw, rel * kt_gw);
    EXPECT_NEAR(t.grain_wall.gn_star, gn_gw, rel * gn_gw);
    EXPECT_NEAR(t.grain_wall.gt_star, gt_gw, rel * gt_gw);
    EXPECT_NEAR(t.beta, beta, rel * std::fabs(beta));
    EXPECT_NEAR(t.grain_mass, m, rel * m);
    EXPECT_EQ(t.grain_grain.mu, mat.friction);
    EXPECT_EQ(t.grain_wall.mu, mat.friction);
  }
}

// Hertz identity (physics.md §6 "static Hertz"): kn* = (4/3) E* sqrt(R*) with
// E* = E / (2 (1 - nu^2)), R* = d/4 grain-grain and d/2 grain-wall. Round-off: relative 1e-12.
TEST(TableOne, HertzIdentityForNormalStiffness) {
  const Material mat;
  const double e_star = mat.young / (2.0 * (1.0 - mat.poisson * mat.poisson));
  const TableI t = table_one(mat);
  const double gg = 4.0 / 3.0 * e_star * std::sqrt(mat.diameter / 4.0);
  const double gw = 4.0 / 3.0 * e_star * std::sqrt(mat.diameter / 2.0);
  EXPECT_NEAR(t.grain_grain.kn_star, gg, 1e-12 * gg);
  EXPECT_NEAR(t.grain_wall.kn_star, gw, 1e-12 * gw);
  // The sphere-plane stiffness is sqrt(2) times the grain-grain one (R* doubles).
  EXPECT_NEAR(t.grain_wall.kn_star / t.grain_grain.kn_star, std::sqrt(2.0), 1e-12);
}

// Table I caption: beta = ln e / sqrt(ln^2 e + pi^2) = -0.1605 for e = 0.6, and beta = 0 (no
// damping at all) for e = 1.
TEST(TableOne, DampingBetaFromRestitution) {
  EXPECT_NEAR(damping_beta(0.6), -0.160493, 1e-6);
  EXPECT_EQ(damping_beta(1.0), 0.0);
  Material elastic;
  elastic.restitution = 1.0;
  const TableI t = table_one(elastic);
  EXPECT_EQ(t.grain_grain.gn_star, 0.0);
  EXPECT_EQ(t.grain_grain.gt_star, 0.0);
  EXPECT_EQ(t.grain_wall.gn_star, 0.0);
  EXPECT_EQ(t.grain_wall.gt_star, 0.0);
}

} // namespace
} // namespace granlift
