// summary.json (study/summary.hpp): every key of the table is written, the optional
// measurements only when made; Cd and lift / buoyancy are their definitions; the steady window
// and its standard errors; the campaign's columns are summary keys.
#include <cmath>
#include <numbers>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "granlift/campaign/index.hpp"
#include "granlift/core/material.hpp"
#include "granlift/study/summary.hpp"

namespace granlift::study {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  StudyConfig cfg = load_study_config(GRANLIFT_SOURCE_DIR "/configs/campaigns/smoke_base.toml");
  StudyGeometry geo = study_geometry(cfg);
  BedMeasure bed{.surface = 0.02, .phi_bulk = 0.6, .rho_bulk = 1500, .h = 0.01, .lid_load = 0,
                 .h_tilde = 0.012, .P0 = 1500 * kGravity * 0.012, .inertial_number = 0.01,
                 .bulk = 500, .bottom = 40, .lid = 0};
  SteadyStats steady{{2.0, 0.2, 0.05}, {0.5, 0.1, 0.02}, {0, 0, 0}, {30, 2, 1}, 100};
  HealthRecord health;

  SummaryInputs inputs(std::optional<AngularSummary> angular, std::optional<std::int64_t> fields) {
    return {cfg, geo, bed, bed, steady, 0.4, 580, 1000, 400, 2.0, 1.0, 1.0e6, 4.0e5, 1, 1, true,
            health, angular, fields};
  }
};

std::set<std::string> keys_of(const nlohmann::json &j) {
  std::set<std::string> out;
  for (const auto &[k, v] : j.items())
    out.insert(k);
  return out;
}

TEST(Summary, EveryKeyOfTheTableIsWrittenWhenEverythingWasSampled) {
  Fixture f;
  const nlohmann::json j = summary_json(f.inputs(AngularSummary{5.0, 0.1, 2.5, 40}, 12));
  std::set<std::string> table;
  for (const SummaryKey &k : summary_keys()) {
    EXPECT_TRUE(table.insert(std::string(k.key)).second) << "key twice: " << k.key;
    EXPECT_FALSE(k.doc.empty()) << k.key;
  }
  EXPECT_EQ(keys_of(j), table);
  EXPECT_DOUBLE_EQ(double(j["sigma_n_front_over_P0"]), 5.0);
  EXPECT_EQ(j["fields_samples"], 12);
}

TEST(Summary, MeasurementsNotMadeAreLeftOut) {
  Fixture f;
  const nlohmann::json j = summary_json(f.inputs(std::nullopt, std::nullopt));
  for (const char *k : {"sigma_n_front_over_P0", "sigma_n_rear_over_P0", "eq4_lift_over_buoyancy",
                        "angular_samples", "fields_samples"})
    EXPECT_FALSE(j.contains(k)) << k;
  EXPECT_TRUE(j.contains("Cd"));
}

TEST(Summary, CdAndLiftOverBuoyancyAreTheirDefinitions) {
  Fixture f;
  const nlohmann::json j = summary_json(f.inputs(std::nullopt, std::nullopt));
  const double D = f.geo.D, L = f.geo.Ly, rho = f.bed.rho_bulk;
  // Cd = drag / (rho g h~ D L), lift / buoyancy = lift / (rho g pi D^2 L / 4).
  EXPECT_NEAR(double(j["Cd"]), 2.0 / (rho * 9.81 * 0.012 * D * L), 1e-12 * double(j["Cd"]));
  EXPECT_NEAR(double(j["lift_over_buoyancy"]), 0.5 / (rho * 9.81 * std::numbers::pi * D * D * L / 4),
              1e-12 * double(j["lift_over_buoyancy"]));
  EXPECT_NEAR(double(j["Cd_sem"]) / double(j["Cd"]), 0.05 / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(double(j["h_tilde_over_D"]), 0.012 / D);
  EXPECT_DOUBLE_EQ(double(j["particle_steps_per_s"]), 1.0e6 / 2.0);
  EXPECT_EQ(j["mode"], "lid");
}

TEST(Summary, SteadyWindowLeavesOutRowZeroAndTheStartUp) {
  ForceRows rows;
  // Row 0 (the bed at rest) and the start-up below 1 D carry values that would show in the mean.
  rows.push_back({0, 0.0, 0.0, 100.0, 100.0, 0.0, 0});
  for (int k = 1; k <= 200; ++k) {
    const double x = k / 100.0;
    rows.push_back({k, x, x, x < 1.0 ? 50.0 : 2.0 + (k % 2 ? 0.5 : -0.5), 1.0, 0.0, 10});
  }
  const SteadyStats st = steady_stats(rows, 1.0);
  EXPECT_EQ(st.samples, 101u);
  EXPECT_NEAR(st.drag.mean, 2.0 - 0.5 / 101, 1e-12); // 51 rows at 1.5, 50 at 2.5
  EXPECT_DOUBLE_EQ(st.lift.mean, 1.0);
  EXPECT_NEAR(st.lift.sem, 0.0, 1e-15);
  // Alternating values: each block of 10 has a mean within 0.05 of 2: a small standard error.
  EXPECT_LT(st.drag.sem, 0.02);
  EXPECT_GT(st.drag.std, 0.49);  // A window from 0 D still leaves row 0 out (its lift of 100 would show in the mean).
  const SteadyStats from_start = steady_stats(rows, 0.0);
  EXPECT_EQ(from_start.samples, 200u);
  EXPECT_DOUBLE_EQ(from_start.lift.mean, 1.0);
}

TEST(Summary, TheCampaignsColumnsAreSummaryKeys) {
  std::set<std::string> table;
  for (const SummaryKey &k : summary_keys())
    table.insert(std::string(k.key));
  for (const std::string &c : campaign::summary_columns())
    EXPECT_TRUE(table.count(c)) << c << " is not a summary.json key";
}

} // namespace
} // namespace granlift::study
