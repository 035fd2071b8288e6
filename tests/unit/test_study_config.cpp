// The study config: [study] and friends -> validated StudyConfig, errors naming the key,
// warnings, the resolved config.
#include "granlift/io/study_config.hpp"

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
  EXPECT_EQ(c.dt, 1e-5);
  EXPECT_EQ(c.skin, 0.1 * 1.5e-3);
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
