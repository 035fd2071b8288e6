// A quick-like lift study end to end (study/runner.hpp) on a tiny box and a short drive: every
// output file is written and well formed, and a second run from the saved packing works.
// tests/data/tiny_lid_study.toml: box 10 x 4 x 20 d, D/d = 3.3, lid mode, drive 0.4 D.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/study_config.hpp"
#include "granlift/study/progress_file.hpp"
#include "granlift/study/runner.hpp"

namespace granlift::study {
namespace {

namespace fs = std::filesystem;

// The tiny study of the tests (tests/data/tiny_lid_study.toml).
const fs::path kConfig = GRANLIFT_SOURCE_DIR "/tests/data/tiny_lid_study.toml";

std::string read(const fs::path &p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string &line, char sep) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string item;
  while (std::getline(s, item, sep))
    out.push_back(item);
  return out;
}

// Rows of a CSV with the given header, every field parsed as a finite number.
std::vector<std::vector<double>> numeric_csv(const fs::path &file, const std::string &header) {
  std::ifstream f(file);
  std::string line;
  EXPECT_TRUE(std::getline(f, line)) << file;
  EXPECT_EQ(line, header) << file;
  const std::size_t columns = split(header, ',').size();
  std::vector<std::vector<double>> rows;
  while (std::getline(f, line)) {
    const auto fields = split(line, ',');
    EXPECT_EQ(fields.size(), columns) << file << ": " << line;
    std::vector<double> row;
    for (const std::string &v : fields) {
      std::size_t used = 0;
      const double x = std::stod(v, &used);
      EXPECT_EQ(used, v.size()) << file << ": '" << v << "'";
      EXPECT_TRUE(std::isfinite(x)) << file << ": " << line;
      row.push_back(x);
    }
    rows.push_back(row);
  }
  return rows;
}

class StudyRun : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("granlift_study_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(StudyRun, WritesEveryOutputWellFormedAndReusesItsPacking) {
  const StudyConfig cfg = load_study_config(kConfig);
  StudyRunOptions opt;
  opt.echo = false;
  const fs::path out = dir / "run";
  const nlohmann::json ret = run_study(cfg, out, opt);

  for (const char *name : {"config.resolved.toml", "log.txt", "progress.json", "packing.csv",
                           "packing.json", "packing.h5", "forces.csv", "summary.json",
                           "final_state.csv", "series.csv", "stress_angular.csv", "fields.h5",
                           "fields.xdmf"})
    EXPECT_TRUE(fs::exists(out / name) && fs::file_size(out / name) > 0) << name;
  for (const auto &e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos)
        << "temporary file left: " << e.path();

  // forces.csv: row 0 is the bed at rest, then one row every sample_every steps.
  const auto forces = numeric_csv(out / "forces.csv",
                                  "step,time_s,displacement_D,drag_N,lift_N,force_y_N,contacts");
  const double D = cfg.study.cylinder_diameter;
  const std::int64_t n_drive = std::llround(cfg.study.displacement_D * D / (cfg.study.U0 * cfg.time.dt));
  ASSERT_EQ(forces.size(), std::size_t(n_drive / cfg.study.sample_every + 1));
  for (std::size_t k = 0; k < forces.size(); ++k) {
    EXPECT_EQ(forces[k][0], double(k * cfg.study.sample_every));
    EXPECT_NEAR(forces[k][1], forces[k][0] * cfg.time.dt, 1e-12);
    EXPECT_NEAR(forces[k][2], cfg.study.U0 * forces[k][1] / D, 1e-9);
    EXPECT_GE(forces[k][6], 0.0);
  }
  EXPECT_NEAR(forces.back()[2], cfg.study.displacement_D, 1e-6);

  // progress.json: the last progress line, the drive's end.
  const auto progress = read_progress(out / "progress.json");
  ASSERT_TRUE(progress);
  EXPECT_EQ(progress->phase, kDrivePhase);
  EXPECT_EQ(progress->done, n_drive);
  EXPECT_EQ(progress->total, n_drive);
  EXPECT_EQ(progress->left_s, 0.0);

  // summary.json: the keys of the issue, finite.
  const nlohmann::json j = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(j, ret);
  EXPECT_EQ(j.at("mode"), "lid");
  for (const char *key : {"D_over_d",
                          "h_over_D",
                          "h_tilde_over_D",
                          "phi_bulk",
                          "rho_bulk",
                          "P0_Pa",
                          "inertial_number",
                          "drag_N",
                          "drag_std_N",
                          "lift_N",
                          "lift_std_N",
                          "Cd",
                          "lift_over_buoyancy",
                          "lift_over_buoyancy_std",
                          "steady_window_D",
                          "particles",
                          "steps",
                          "wall_s",
                          "particle_steps_per_s",
                          "threads",
                          "cylinder_center_x_m",
                          "cylinder_center_z_m",
                          "cylinder_diameter_m",
                          "U0",
                          "sigma_n_front_over_P0",
                          "sigma_n_rear_over_P0",
                          "eq4_lift_over_buoyancy"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    ASSERT_TRUE(j.at(key).is_number()) << key << " = " << j.at(key);
    EXPECT_TRUE(std::isfinite(j.at(key).get<double>())) << key;
  }
  EXPECT_NEAR(j.at("D_over_d").get<double>(), 3.3, 1e-12);
  EXPECT_GT(j.at("phi_bulk").get<double>(), 0.5);
  EXPECT_GT(j.at("P0_Pa").get<double>(), 0.0);
  EXPECT_GT(j.at("drag_N").get<double>(), 0.0) << "the bed drags the cylinder along +x";
  // h~ = h + (pi d / 6)(rho*_g / rho) in lid mode.
  const double h_lid_D = std::numbers::pi / 6.0 * 60.0 / j.at("phi_bulk").get<double>() / 3.3;
  EXPECT_NEAR(j.at("h_tilde_over_D").get<double>(), j.at("h_over_D").get<double>() + h_lid_D, 1e-9);

  // The resolved config reads back to the same values.
  const StudyConfig back = parse_study_config(read(out / "config.resolved.toml"), dir);
  StudyConfig text_of_cfg = cfg;
  text_of_cfg.source.clear(); // its header names the file it came from
  EXPECT_EQ(to_toml(back), to_toml(text_of_cfg));

  // The states are particle files; the angular stress has M = 64 rows.
  const Particles final_state = read_particle_csv(out / "final_state.csv");
  EXPECT_EQ(final_state.size(), j.at("particles").get<std::size_t>());
  const Particles packing = read_particle_csv(out / "packing.csv");
  EXPECT_EQ(packing.size(), final_state.size());
  const auto ang =
      numeric_csv(out / "stress_angular.csv", "theta_rad,sigma_n_Pa,sigma_t_Pa,sigma_n_over_P0");
  EXPECT_EQ(ang.size(), 64u);
  numeric_csv(out / "series.csv",
              "step,time_s,kinetic_J,rotational_J,contacts,cylinder_fx_N,cylinder_fy_N,"
              "cylinder_fz_N,bottom_fx_N,bottom_fz_N");
  const std::string log = read(out / "log.txt");
  for (const char *what :
       {"h~ =", "P0 =", "inertial number", "particles:", "of the paper's", "settled after", "Cd ="})
    EXPECT_NE(log.find(what), std::string::npos) << what;
  EXPECT_NE(read(out / "fields.xdmf").find("fields.h5"), std::string::npos);

  // A second drive from the saved packing: same grains, no pouring.
  const StudyConfig again =
      load_study_config(kConfig, {"study.packing_file=\"" + (out / "packing.csv").string() + "\"",
                                  "study.U0=0.025", "study.displacement_D=0.2"});
  const nlohmann::json j2 = run_study(again, dir / "again", opt);
  EXPECT_EQ(j2.at("particles"), j.at("particles"));
  EXPECT_EQ(read(dir / "again" / "log.txt").find("pour to"), std::string::npos);
  EXPECT_NEAR(j2.at("phi_bulk").get<double>(), j.at("phi_bulk").get<double>(), 0.01);
  EXPECT_NE(read(dir / "again" / "log.txt").find("restored exactly"), std::string::npos);

  // The packing holds the whole state (packing.h5, contact history included): the same drive
  // from it is bitwise the first run's drive.
  const StudyConfig same =
      load_study_config(kConfig, {"study.packing_file=\"" + (out / "packing.csv").string() + "\""});
  run_study(same, dir / "same", opt);
  EXPECT_TRUE(read(dir / "same" / "forces.csv") == read(out / "forces.csv"));
  EXPECT_TRUE(read(dir / "same" / "final_state.csv") == read(out / "final_state.csv"));
  EXPECT_EQ(read(dir / "same" / "log.txt").find("settled after"), std::string::npos)
      << "no settling again";
}

// The other two modes through the runner (a very short drive): their summaries carry their
// h~, and lid_no_gravity has switched the bulk's gravity off.
TEST_F(StudyRun, FreeSurfaceAndNoGravityModesRunThrough) {
  StudyRunOptions opt;
  opt.echo = false;
  for (const char *mode : {"free_surface", "lid_no_gravity"}) {
    const StudyConfig cfg = load_study_config(
        kConfig, {fmt::format("study.mode=\"{}\"", mode), "study.displacement_D=0.1",
                  "study.steady_after_D=0.05", "study.polydispersity=0.1",
                  "study.box_d=[10, 5, 20]", "fields.enabled=false"});
    const nlohmann::json j = run_study(cfg, dir / mode, opt);
    EXPECT_EQ(j.at("mode"), mode);
    const double h = j.at("h_over_D").get<double>(), ht = j.at("h_tilde_over_D").get<double>();
    if (std::string(mode) == "free_surface") {
      EXPECT_EQ(ht, h);
      EXPECT_EQ(j.at("lid_grains"), 0);
    } else {
      const double h_lid = std::numbers::pi / 6.0 * 60.0 / j.at("phi_bulk").get<double>() / 3.3;
      EXPECT_NEAR(ht, h_lid, 1e-9);
      EXPECT_NE(read(dir / mode / "log.txt").find("gravity off for the bulk"), std::string::npos);
    }
    EXPECT_TRUE(std::isfinite(j.at("Cd").get<double>()));
    // Polydisperse bulk: diameters spread over d [0.9, 1.1].
    const Particles p = read_particle_csv(dir / mode / "final_state.csv");
    double lo = 1, hi = 0;
    for (double r : p.radius)
      lo = std::min(lo, 2 * r), hi = std::max(hi, 2 * r);
    EXPECT_GE(lo, 0.9 * 1.5e-3 - 1e-12);
    EXPECT_LE(hi, 1.1 * 1.5e-3 + 1e-12);
    EXPECT_GT(hi - lo, 0.15 * 1.5e-3);
  }
}

TEST_F(StudyRun, PackingThatDoesNotMatchTheConfigIsRefused) {
  std::ofstream(dir / "packing.csv") << "id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n";
  std::ofstream(dir / "packing.json")
      << R"({"format": "granlift-packing-1", "box_m": [0.03, 0.006, 0.03],
             "grain_diameter_m": 0.0015, "grain_density": 2500.0, "bottom_ids": [0, 0],
             "lid_ids": [0, 0], "next_id": 0, "lid_density_ratio": 0.0,
             "cylinder": {"cx_m": 0.0075, "cz_m": 0.00792, "diameter_m": 0.00495}})";
  const StudyConfig cfg =
      load_study_config(kConfig, {"study.packing_file=\"" + (dir / "packing.csv").string() + "\""});
  StudyRunOptions opt;
  opt.echo = false;
  try {
    run_study(cfg, dir / "out", opt);
    FAIL() << "a packing with another box was accepted";
  } catch (const InputError &e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'study.packing_file'"), std::string::npos) << m;
    EXPECT_NE(m.find("box"), std::string::npos) << m;
  }
}

} // namespace
} // namespace granlift::study
