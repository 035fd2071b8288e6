// The study config: [study] and friends -> validated StudyConfig, errors naming the key,
// warnings, the resolved config.
#include "granlift/io/errors.hpp"
#include "granlift/io/study_config.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sys/wait.h>

namespace granlift {
namespace {

namespace fs = std::filesystem;

const std::string minimal = R"([study]
mode = "lid"
D_over_d = 3.3
box_d = [48, 6, 40]
depth_over_D = 3
)";

std::string error_of(const std::string &text, const std::vector<std::string> &overrides = {}) {
  try {
    parse_study_config(text, "/base", overrides);
  } catch (const InputError &e) {
    return e.what();
  }
  return {};
}

::testing::AssertionResult contains(const std::string &text, const std::string &part) {
  if (text.find(part) != std::string::npos)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

TEST(StudyConfig, MinimalConfigTakesTheDefaults) {
  const StudyConfig c = parse_study_config(minimal, "/base");
  EXPECT_EQ(c.study.mode, StudyMode::lid);
  EXPECT_DOUBLE_EQ(c.study.cylinder_diameter, 3.3 * 1.5e-3);
  EXPECT_EQ(c.study.axis_height_over_D, 4.0); // max(depth_over_D, 4)
  EXPECT_EQ(c.study.steady_after_D, 2.0);
  EXPECT_EQ(c.study.polydispersity, 0.0);
  EXPECT_EQ(c.study.seed, 1u);
  EXPECT_TRUE(c.study.packing_file.empty());
  EXPECT_EQ(c.time.dt, 1e-5);
  EXPECT_EQ(c.neighbor.skin, 0.1 * 1.5e-3);
  EXPECT_EQ(c.fields.grid, (std::array<std::int64_t, 3>{120, 3, 120}));
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
}

TEST(StudyConfig, CylinderDiameterInMetresGivesDOverD) {
  std::string text = minimal;
  text.replace(text.find("D_over_d = 3.3"), 14, "cylinder_diameter = 0.006");
  const StudyConfig c = parse_study_config(text, "/base");
  EXPECT_DOUBLE_EQ(c.study.D_over_d, 4.0);
  EXPECT_TRUE(contains(error_of(minimal + "cylinder_diameter = 0.006\n"), "not both"));
}

TEST(StudyConfig, PackingFileIsResolvedAgainstTheConfigFolder) {
  const StudyConfig c =
      parse_study_config(minimal + "packing_file = \"runs/a/packing.csv\"\n", "/base");
  EXPECT_EQ(c.study.packing_file, fs::path("/base/runs/a/packing.csv"));
}

TEST(StudyConfigErrors, UnknownKeysSuggestTheNearestOrTheirSection) {
  EXPECT_EQ(error_of(minimal + "depht_over_D = 3\n"),
            "unknown key 'study.depht_over_D' (did you mean 'study.depth_over_D'?)");
  EXPECT_EQ(error_of(minimal + "[time]\nU0 = 0.01\n"),
            "unknown key 'time.U0' (did you mean 'study.U0'?)");
  EXPECT_TRUE(contains(error_of(minimal + "[time]\nsteps = 10\n"), "'time.steps' is not used"));
  EXPECT_TRUE(contains(error_of(minimal, {"study.sead=3"}), "did you mean 'study.seed'"));
}

TEST(StudyConfigErrors, WrongValuesNameTheKey) {
  const struct {
    std::string extra;
    std::string expected;
  } cases[] = {
      {"U0 = -1\n", "'study.U0' must be > 0"},
      {"U0 = \"fast\"\n", "'study.U0' must be a number"},
      {"seed = 1.5\n", "'study.seed' must be an integer"},
      {"polydispersity = 0.7\n", "'study.polydispersity'"},
      {"size_distribution = \"normal\"\n", "'study.size_distribution' must be \"uniform\" or"},
      {"size_distribution = \"truncated_normal\"\n", "'study.size_std' must be > 0"},
      {"size_std = 0.05\n", "'study.size_std' = 0.05 applies to size_distribution"},
      {"size_distribution = \"truncated_normal\"\nsize_std = 0.05\npolydispersity = 0.1\n",
       "'study.polydispersity' = 0.1 applies to"},
      {"size_distribution = \"truncated_normal\"\nsize_std = 0.2\nsize_cut = 3\n",
       "'study.size_std' x 'study.size_cut'"},
      {"size_std = 0.3\n", "'study.size_std'"},
      {"size_cut = 0.1\n", "'study.size_cut'"},
      {"steady_after_D = 20\n", "'study.steady_after_D'"},
      {"axis_height_over_D = 0.6\n", "'study.axis_height_over_D'"},
      {"lid_density_ratio = 0.5\n", "'study.lid_density_ratio'"},
      {"sample_every = 0\n", "'study.sample_every' must be > 0"},
      {"[time]\ndt = 1e-4\n", "'time.dt'"},
      {"[fields]\ngrid = [10, 0, 10]\n", "'fields.grid'"},
      {"[output]\nplots = 1\n", "'output.plots' must be true or false"},
  };
  for (const auto &c : cases)
    EXPECT_TRUE(contains(error_of(minimal + c.extra), c.expected));
  EXPECT_TRUE(contains(error_of(minimal, {"study.mode=\"deep\""}), "'study.mode' must be"));
  EXPECT_TRUE(contains(error_of(minimal, {"study.box_d=[48, 6, 20]"}),
                       "'study.box_d' Lz = 20 d leaves no room"));
  EXPECT_TRUE(contains(error_of(minimal, {"study.box_d=[6, 6, 30]"}), "'study.box_d' Lx"));
  EXPECT_TRUE(contains(error_of(minimal, {"study.box_d=[48, 2, 30]"}), "'study.box_d' Ly"));
  EXPECT_TRUE(contains(error_of("[study]\nmode = \"lid\"\nbox_d = [48, 6, 30]\n"
                                "depth_over_D = 3\n"),
                       "missing required key 'study.D_over_d'"));
}

// The geometry of study_geometry() (study/protocol.cpp): axis at x = Lx/2, z = axis_height_over_D
// D; the top of the bottom monolayer at z = d; the target surface depth_over_D D above the axis.
// minimal: D = 3.3 d, box 48 x 6 x 40 d, axis at 4 D = 13.2 d, surface at 7 D = 23.1 d.
TEST(StudyConfigErrors, CylinderOutsideTheBoxOrBelowTheBedIsRefused) {
  EXPECT_EQ(error_of(minimal + "axis_height_over_D = 0.6\n"),
            "'study.axis_height_over_D' = 0.6 puts the cylinder within 2 d of the bottom layer: "
            "at least 1.409");
  EXPECT_EQ(error_of(minimal + "axis_height_over_D = 1.41\n"), "");
  EXPECT_EQ(error_of(minimal + "axis_height_over_D = 12\n"),
            "'study.axis_height_over_D' = 12 puts the top of the cylinder at 41.25 d, above the "
            "box (Lz = 40 d)");
  EXPECT_EQ(error_of(minimal, {"study.depth_over_D=9", "study.axis_height_over_D=4"}),
            "'study.box_d' Lz = 40 d leaves no room to pour: the surface ends at 42.9 d "
            "(axis_height_over_D + depth_over_D = 13 D), so Lz must be at least 46.9 d");
  // The lid needs one more d than a free surface.
  EXPECT_TRUE(contains(error_of(minimal, {"study.box_d=[48, 6, 27]"}),
                       "'study.box_d' Lz = 27 d leaves no room to pour"));
  EXPECT_EQ(error_of(minimal, {"study.box_d=[48, 6, 27]", "study.mode=free_surface"}), "");
  EXPECT_EQ(error_of(minimal, {"study.D_over_d=46"}),
            "'study.box_d' Lx = 48 d must exceed the cylinder diameter by 4 d (D = 46 d)");
  EXPECT_TRUE(
      contains(error_of(minimal, {"study.box_d=[4.5, 6, 40]", "study.D_over_d=0.5",
                                  "study.axis_height_over_D=8", "study.polydispersity=0.4"}),
               "'study.box_d' Lx = 4.5 d is too narrow"));
}

// Every size, count and interval that must be positive.
TEST(StudyConfigErrors, ZeroAndNegativeSizesCountsAndIntervalsAreRefused) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"study.box_d=[0, 6, 40]", "'study.box_d' element 0 must be > 0, got 0"},
      {"study.box_d=[48, -6, 40]", "'study.box_d' element 1 must be > 0, got -6"},
      {"study.D_over_d=0", "'study.D_over_d' must be > 0, got 0"},
      {"study.D_over_d=-3.3", "'study.D_over_d' must be > 0, got -3.3"},
      {"study.depth_over_D=0", "'study.depth_over_D' must be >= 0.5"},
      {"study.U0=0", "'study.U0' must be > 0 m/s, got 0"},
      {"study.U0=-0.02", "'study.U0' must be > 0 m/s, got -0.02"},
      {"study.displacement_D=0", "'study.displacement_D' must be > 0, got 0"},
      {"study.displacement_D=-10", "'study.displacement_D' must be > 0, got -10"},
      {"study.steady_after_D=-1", "'study.steady_after_D' must lie in [0, displacement_D"},
      {"study.lid_density_ratio=0", "'study.lid_density_ratio' must be >= 1, got 0"},
      {"study.lid_density_ratio=-100", "'study.lid_density_ratio' must be >= 1, got -100"},
      {"study.sample_every=0", "'study.sample_every' must be > 0, got 0"},
      {"study.settle_check_every=-200", "'study.settle_check_every' must be > 0, got -200"},
      {"study.settle_window=0", "'study.settle_window' must be > 0, got 0"},
      {"study.settle_max_steps=0", "'study.settle_max_steps' must be > 0, got 0"},
      {"study.settle_energy=0", "'study.settle_energy' must be > 0, got 0"},
      {"study.pour_energy=-1e-3", "'study.pour_energy' must be > 0, got -0.001"},
      {"study.pour_slab_d=0", "'study.pour_slab_d' must be >= 2"},
      {"study.pour_fill=0", "'study.pour_fill' must lie in (0, 0.35]"},
      {"material.diameter=0", "'material.diameter' must be > 0, got 0"},
      {"material.diameter=-1.5e-3", "'material.diameter' must be > 0, got -0.0015"},
      {"time.dt=0", "'time.dt' must be > 0, got 0"},
      {"neighbor.skin=-1e-4", "'neighbor.skin' must be >= 0, got -0.0001"},
      {"fields.grid=[120, 0, 120]", "'fields.grid' element 1 must lie in [1, 4096], got 0"},
      {"fields.grid=[-1, 3, 120]", "'fields.grid' element 0 must lie in [1, 4096], got -1"},
      {"fields.window_d=0", "'fields.window_d' must be > 0, got 0"},
      {"fields.every=0", "'fields.every' must be > 0, got 0"},
      {"output.series_every=0", "'output.series_every' must be > 0, got 0"},
      {"output.angular_every=-10", "'output.angular_every' must be > 0, got -10"},
  };
  for (const auto &[ov, expected] : cases) {
    SCOPED_TRACE(ov);
    EXPECT_TRUE(contains(error_of(minimal, {ov}), expected));
  }
  std::string by_size = minimal;
  by_size.replace(by_size.find("D_over_d = 3.3"), 14, "cylinder_diameter = -0.005");
  EXPECT_EQ(error_of(by_size), "'study.cylinder_diameter' must be > 0, got -0.005");
}

TEST(StudyConfigErrors, WrongTypesNameTheKeyAndTheExpectedType) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"study.box_d=[48, 6]", "'study.box_d' must be an array of 3 numbers [Lx, Ly, Lz], got array of "
                              "2 elements"},
      {"study.box_d=48", "'study.box_d' must be an array of 3 numbers"},
      {"study.D_over_d=\"3.3\"", "'study.D_over_d' must be a number, got string \"3.3\""},
      {"study.mode=3", "'study.mode' must be a string, got integer 3"},
      {"study.seed=-1", "'study.seed' must be >= 0, got -1"},
      {"study.packing_file=3", "'study.packing_file' must be a string, got integer 3"},
      {"study.sample_every=1e2", "'study.sample_every' must be an integer, got floating-point 100"},
      {"fields.grid=[10, 10]", "'fields.grid' must be an array of 3 numbers [nx, ny, nz]"},
      {"fields.grid=[10.5, 3, 10]", "'fields.grid' element 0 must be a whole number, got 10.5"},
      {"fields.grid=[1e30, 3, 10]", "'fields.grid' element 0 must lie in [1, 4096], got 1e+30"},
      {"fields.enabled=\"yes\"", "'fields.enabled' must be true or false, got string \"yes\""},
      {"output.angular_stress=0", "'output.angular_stress' must be true or false, got integer 0"},
  };
  for (const auto &[ov, expected] : cases) {
    SCOPED_TRACE(ov);
    EXPECT_TRUE(contains(error_of(minimal, {ov}), expected));
  }
  EXPECT_EQ(error_of("[study]\nmode = \"lid\"\nD_over_d = 3.3\ndepth_over_D = 3\n"),
            "missing required key 'study.box_d' (an array of 3 numbers [Lx, Ly, Lz])");
  EXPECT_EQ(error_of("[study]\nD_over_d = 3.3\nbox_d = [48, 6, 40]\ndepth_over_D = 3\n"),
            "missing required key 'study.mode' (a string)");
  EXPECT_EQ(error_of("[study]\nmode = \"lid\"\nD_over_d = 3.3\nbox_d = [48, 6, 40]\n"),
            "missing required key 'study.depth_over_D' (a number)");
  EXPECT_TRUE(contains(error_of("study = 3\n"), "'study' must be a table"));
}

TEST(StudyConfigErrors, SizesBeyondAnyMachineAreRefused) {
  EXPECT_TRUE(
      contains(error_of(minimal, {"study.box_d=[1e5, 1e3, 1e5]"}),
               "'study.box_d' = [100000, 1000, 100000] holds 1e+13 d^3: at most 1e+08 d^3"));
  EXPECT_TRUE(contains(error_of(minimal, {"fields.grid=[4096, 4096, 4096]"}),
                       "'fields.grid' = [4096, 4096, 4096] has 6.87e+10 points: at most 1e+07"));
  EXPECT_TRUE(contains(error_of(minimal, {"study.U0=1e-12"}),
                       "'study.U0' = 1e-12 m/s makes the drive of displacement_D = 10 D last "
                       "4.95e+15 steps of 1e-05 s: at most 1e+12"));
}

// The heaviest lid: one lid sphere's weight must not compress a grain-grain Hertz contact by
// more than 0.02 d (kMaxLidOverlap in io/study_config.cpp): rho*/rho_g <= kn* (0.02 d)^1.5 / (m g).
TEST(StudyConfigErrors, LidHeavierThanTheHertzOverlapBoundIsRefused) {
  const Material spec;
  const TableI t = table_one(spec);
  const double bound =
      t.grain_grain.kn_star * std::pow(0.02 * spec.diameter, 1.5) / (t.grain_mass * 9.81);
  EXPECT_NEAR(bound, 306.9, 0.1);
  EXPECT_EQ(error_of(minimal, {"study.lid_density_ratio=306"}), "");
  EXPECT_EQ(error_of(minimal, {"study.lid_density_ratio=210"}), ""); // the paper's heaviest
  EXPECT_EQ(error_of(minimal, {"study.lid_density_ratio=400"}),
            "'study.lid_density_ratio' = 400 is too heavy for this material: one lid sphere's "
            "weight compresses a Hertz contact by 0.0239 d, at most 0.02 d is accepted, i.e. "
            "lid_density_ratio <= 306.9");
  EXPECT_TRUE(
      contains(error_of(minimal, {"study.lid_density_ratio=400", "study.mode=lid_no_gravity"}),
               "lid_density_ratio <= 306.9"));
  // Without a lid the ratio is unused.
  EXPECT_EQ(error_of(minimal, {"study.lid_density_ratio=400", "study.mode=free_surface"}), "");
  // Ten times stiffer grains take ten times heavier lids (with the shorter step they need).
  EXPECT_EQ(
      error_of(minimal, {"study.lid_density_ratio=3000", "material.young=5e7", "time.dt=5e-6"}),
      "");
}

TEST(StudyConfig, ACylinderGivenInMetresReadsBackToTheSameRun) {
  std::string text = minimal;
  text.replace(text.find("D_over_d = 3.3"), 14, "cylinder_diameter = 0.005");
  const StudyConfig c = parse_study_config(text, "/base");
  const StudyConfig back = parse_study_config(to_toml(c), "/base");
  EXPECT_EQ(back.study.cylinder_diameter, c.study.cylinder_diameter);
  EXPECT_EQ(back.study.D_over_d, c.study.D_over_d);
  EXPECT_EQ(to_toml(back), to_toml(c));
}

// A stiffer material with dt following its Rayleigh time: E ten times the paper's 5 MPa
// shortens T_R by sqrt(10); dt_over_rayleigh gives dt = f T_R, and the resolved config (dt, the
// fraction as a comment) reads back to the same step.
TEST(StudyConfig, TimeStepFollowsTheRayleighTimeOfAStifferMaterial) {
  const StudyConfig soft = parse_study_config(minimal + "[time]\ndt_over_rayleigh = 0.1\n", "/b");
  const StudyConfig stiff = parse_study_config(
      minimal + "[material]\nyoung = 5e7\n[time]\ndt_over_rayleigh = 0.1\n", "/b");
  EXPECT_DOUBLE_EQ(soft.time.dt, 0.1 * rayleigh_time(soft.material));
  EXPECT_DOUBLE_EQ(stiff.time.dt, 0.1 * rayleigh_time(stiff.material));
  EXPECT_NEAR(soft.time.dt / stiff.time.dt, std::sqrt(10.0), 1e-12);
  const StudyConfig back = parse_study_config(to_toml(stiff), "/b");
  EXPECT_EQ(back.time.dt, stiff.time.dt);
  EXPECT_TRUE(contains(error_of(minimal + "[time]\ndt = 1e-6\ndt_over_rayleigh = 0.1\n"),
                       "give one of 'time.dt' and 'time.dt_over_rayleigh', not both"));
  EXPECT_TRUE(contains(error_of(minimal + "[time]\ndt_over_rayleigh = 0.25\n"),
                       "'time.dt_over_rayleigh' must lie in (0, 0.2]"));
  // The paper's dt = 1e-5 s is too long for E = 50 MPa (T_R / 5 = 9.0e-6 s): refused.
  EXPECT_TRUE(contains(error_of(minimal + "[material]\nyoung = 5e7\n"), "'time.dt'"));
}

TEST(StudyConfig, DriveLongerThanTheBoxIsWarnedAbout) {
  const StudyConfig c = parse_study_config(minimal + "displacement_D = 40\n", "/base");
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_TRUE(contains(c.warnings[0], "longer than the box"));
}

TEST(StudyConfig, ResolvedConfigReadsBackToTheSameValues) {
  const StudyConfig c = parse_study_config(
      minimal + "polydispersity = 0.1\nseed = 9\npacking_file = \"p.csv\"\n"
                "[material]\nfriction = 0.4\n[fields]\nenabled = false\n[output]\nplots = false\n",
      "/base", {"study.mode=lid_no_gravity"});
  const StudyConfig back = parse_study_config(to_toml(c), "/elsewhere");
  EXPECT_EQ(to_toml(back), to_toml(c));
  EXPECT_EQ(back.study.mode, StudyMode::lid_no_gravity);
  EXPECT_EQ(back.study.packing_file, fs::path("/base/p.csv"));
  EXPECT_EQ(back.material.friction, 0.4);
  EXPECT_FALSE(back.fields.enabled);
}

TEST(StudyConfig, StudySectionIsDetected) {
  const fs::path dir =
      fs::temp_directory_path() / ("granlift_study_cfg_" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  std::ofstream(dir / "study.toml") << minimal;
  std::ofstream(dir / "run.toml") << "[time]\nsteps = 1\n";
  EXPECT_TRUE(is_study_config(dir / "study.toml"));
  EXPECT_FALSE(is_study_config(dir / "run.toml"));
  EXPECT_FALSE(is_study_config(dir / "missing.toml"));
  EXPECT_EQ(load_study_config(dir / "study.toml").source, fs::absolute(dir / "study.toml"));
  fs::remove_all(dir);
}

// `granlift run` sends a [study] config to the study runner: bad input is named, exit status 2.
TEST(StudyConfig, CliRefusesABadStudyConfigWithStatus2) {
  const fs::path dir =
      fs::temp_directory_path() / ("granlift_study_cli_" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  std::ofstream(dir / "study.toml") << minimal << "U0 = 0\n";
  const std::string cmd = std::string(GRANLIFT_BINARY) + " run " + (dir / "study.toml").string() +
                          " --out " + (dir / "out").string() + " 2>&1";
  FILE *pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, pipe))
    out.append(buf, n);
  const int st = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 2) << out;
  EXPECT_TRUE(contains(out, "'study.U0' must be > 0"));
  fs::remove_all(dir);
}

// Every preset under configs/ with a [study] section loads; its warnings are printed.
TEST(StudyConfig, PresetsLoad) {
  int n = 0;
  for (const auto &e :
       fs::recursive_directory_iterator(fs::path(GRANLIFT_SOURCE_DIR) / "configs")) {
    if (e.path().extension() != ".toml" || !is_study_config(e.path()))
      continue;
    ++n;
    try {
      const StudyConfig c = load_study_config(e.path());
      for (const std::string &w : c.warnings)
        std::printf("[ preset ] %s: %s\n", e.path().filename().c_str(), w.c_str());
    } catch (const InputError &err) {
      ADD_FAILURE() << e.path() << ": " << err.what();
    }
  }
  EXPECT_GE(n, 1);
}

} // namespace
} // namespace granlift
