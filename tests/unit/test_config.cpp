// The run config: TOML -> validated RunConfig, overrides, errors naming the key, to_toml.
#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <unistd.h>

namespace granlift {
namespace {

namespace fs = std::filesystem;

// Substring check with both strings in the failure message (gtest alone, no gmock).
::testing::AssertionResult contains(const std::string &text, const std::string &part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

const std::string minimal = R"([domain]
x = [0.0, 0.1]
y = [0.0, 0.02]
z = [0.0, 0.2]

[time]
steps = 100

[particles]
file = "state.csv"
)";

const std::string full = R"([domain]
x = [-0.05, 0.05]
y = [0.0, 0.015]
z = [0.0, 0.18]

[material]
diameter = 2e-3
density = 2600.0
young = 6e6
poisson = 0.4
restitution = 0.7
friction = 0.3

[time]
dt = 8e-6
steps = 250000

[gravity]
g = [0.5, 0.0, -9.81]

[particles]
file = "in/state.csv"

[bottom_wall]
z = 0.001
velocity = [0.05, 0.01, 0.0]

[cylinder]
center = [0.01, 0.09]
diameter = 0.005

[neighbor]
skin = 3e-4

[output]
series_every = 250
)";

// Every failure message of one parse; empty when it succeeded.
std::string error_of(const std::string &text, const std::vector<std::string> &overrides = {}) {
  try {
    parse_run_config(text, "/base", overrides);
  } catch (const InputError &e) {
    return e.what();
  }
  return {};
}

void expect_same(const RunConfig &a, const RunConfig &b) {
  EXPECT_EQ(a.domain.x, b.domain.x);
  EXPECT_EQ(a.domain.y, b.domain.y);
  EXPECT_EQ(a.domain.z, b.domain.z);
  EXPECT_EQ(a.material.diameter, b.material.diameter);
  EXPECT_EQ(a.material.density, b.material.density);
  EXPECT_EQ(a.material.young, b.material.young);
  EXPECT_EQ(a.material.poisson, b.material.poisson);
  EXPECT_EQ(a.material.restitution, b.material.restitution);
  EXPECT_EQ(a.material.friction, b.material.friction);
  EXPECT_EQ(a.time.dt, b.time.dt);
  EXPECT_EQ(a.time.steps, b.time.steps);
  EXPECT_EQ(a.gravity.g, b.gravity.g);
  EXPECT_EQ(a.particles.file, b.particles.file);
  ASSERT_EQ(a.bottom_wall.has_value(), b.bottom_wall.has_value());
  if (a.bottom_wall) {
    EXPECT_EQ(a.bottom_wall->z, b.bottom_wall->z);
    EXPECT_EQ(a.bottom_wall->velocity, b.bottom_wall->velocity);
  }
  ASSERT_EQ(a.cylinder.has_value(), b.cylinder.has_value());
  if (a.cylinder) {
    EXPECT_EQ(a.cylinder->center, b.cylinder->center);
    EXPECT_EQ(a.cylinder->diameter, b.cylinder->diameter);
  }
  EXPECT_EQ(a.neighbor.skin, b.neighbor.skin);
  EXPECT_EQ(a.output.series_every, b.output.series_every);
}

// A fresh folder per test (tests/temp_dir.hpp), prefixed with this file's name.
class TempDir : public granlift_test::TempDir {
public:
  TempDir() : granlift_test::TempDir("config") {}
};

void write_text(const fs::path &file, const std::string &text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

TEST(RunConfig, MinimalConfigTakesSpecDefaults) {
  const RunConfig c = parse_run_config(minimal, "/base");
  EXPECT_EQ(c.domain.x, (std::array<double, 2>{0.0, 0.1}));
  EXPECT_EQ(c.domain.z, (std::array<double, 2>{0.0, 0.2}));
  const Material spec;
  EXPECT_EQ(c.material.diameter, spec.diameter);
  EXPECT_EQ(c.material.density, spec.density);
  EXPECT_EQ(c.material.young, spec.young);
  EXPECT_EQ(c.material.poisson, spec.poisson);
  EXPECT_EQ(c.material.restitution, spec.restitution);
  EXPECT_EQ(c.material.friction, spec.friction);
  EXPECT_EQ(c.time.dt, 1e-5);
  EXPECT_EQ(c.time.steps, 100);
  EXPECT_EQ(c.gravity.g, (std::array<double, 3>{0, 0, -9.81}));
  EXPECT_EQ(c.particles.file, fs::path("/base/state.csv"));
  EXPECT_FALSE(c.bottom_wall.has_value());
  EXPECT_FALSE(c.cylinder.has_value());
  EXPECT_EQ(c.neighbor.skin, 0.1 * spec.diameter);
  EXPECT_EQ(c.output.series_every, 1000);
}

TEST(RunConfig, FullConfigReadsEveryKey) {
  const RunConfig c = parse_run_config(full, "/base");
  EXPECT_EQ(c.domain.x, (std::array<double, 2>{-0.05, 0.05}));
  EXPECT_EQ(c.domain.y, (std::array<double, 2>{0.0, 0.015}));
  EXPECT_EQ(c.domain.z, (std::array<double, 2>{0.0, 0.18}));
  EXPECT_EQ(c.material.diameter, 2e-3);
  EXPECT_EQ(c.material.density, 2600.0);
  EXPECT_EQ(c.material.young, 6e6);
  EXPECT_EQ(c.material.poisson, 0.4);
  EXPECT_EQ(c.material.restitution, 0.7);
  EXPECT_EQ(c.material.friction, 0.3);
  EXPECT_EQ(c.time.dt, 8e-6);
  EXPECT_EQ(c.time.steps, 250000);
  EXPECT_EQ(c.gravity.g, (std::array<double, 3>{0.5, 0.0, -9.81}));
  EXPECT_EQ(c.particles.file, fs::path("/base/in/state.csv"));
  ASSERT_TRUE(c.bottom_wall.has_value());
  EXPECT_EQ(c.bottom_wall->z, 0.001);
  EXPECT_EQ(c.bottom_wall->velocity, (std::array<double, 3>{0.05, 0.01, 0.0}));
  ASSERT_TRUE(c.cylinder.has_value());
  EXPECT_EQ(c.cylinder->center, (std::array<double, 2>{0.01, 0.09}));
  EXPECT_EQ(c.cylinder->diameter, 0.005);
  EXPECT_EQ(c.neighbor.skin, 3e-4);
  EXPECT_EQ(c.output.series_every, 250);
}

TEST(RunConfig, IntegersAreAcceptedWhereFloatsAreExpected) {
  const RunConfig c =
      parse_run_config(minimal, "/base", {"domain.x=[0, 1]", "material.density=2500"});
  EXPECT_EQ(c.domain.x, (std::array<double, 2>{0.0, 1.0}));
  EXPECT_EQ(c.material.density, 2500.0);
}

TEST(RunConfigErrors, UnknownKeySuggestsTheNearestKey) {
  EXPECT_EQ(error_of(minimal + "[material]\nyoungs = 5e6\n"),
            "unknown key 'material.youngs' (did you mean 'material.young'?)");
  EXPECT_EQ(error_of(minimal + "[output]\nserie_every = 5\n"),
            "unknown key 'output.serie_every' (did you mean 'output.series_every'?)");
}

TEST(RunConfigErrors, UnknownKeyFarFromAnyListsTheValidKeys) {
  EXPECT_EQ(error_of(minimal + "[output]\nzzzzzz = 5\n"),
            "unknown key 'output.zzzzzz' (valid keys in [output]: series_every, snapshot_every)");
}

TEST(RunConfig, RenamedKeyNamesItsNewName) {
  const std::string expected = "unknown key 'output.every' (renamed 'output.series_every': both "
                               "configs use that name)";
  EXPECT_EQ(error_of(minimal + "[output]\nevery = 5\n"), expected);
  EXPECT_EQ(error_of(minimal, {"output.every=5"}),
            "unknown key 'output.every' in override 'output.every=5' (renamed "
            "'output.series_every': both configs use that name)");
}

TEST(RunConfigErrors, KeyInTheWrongSectionPointsToItsSection) {
  const std::string text = R"([domain]
x = [0.0, 0.1]
y = [0.0, 0.02]
z = [0.0, 0.2]
[time]
steps = 1
density = 2500
[particles]
file = "s.csv"
)";
  EXPECT_EQ(error_of(text), "unknown key 'time.density' (did you mean 'material.density'?)");
  EXPECT_EQ(error_of("dt = 1e-5\n" + minimal), "unknown key 'dt' (did you mean 'time.dt'?)");
}

TEST(RunConfigErrors, UnknownSectionSuggestsTheNearestSection) {
  EXPECT_EQ(error_of(minimal + "[materail]\ndiameter = 1e-3\n"),
            "unknown section [materail] (did you mean 'material'?)");
  EXPECT_EQ(error_of(minimal + "[material.extra]\nfoo = 1\n"),
            "unknown key 'material.extra' (valid keys in [material]: diameter, density, young, "
            "poisson, restitution, friction, contact_law, contact_time, rolling_friction, "
            "rolling_damping)");
}

// The linear law's keys: a contact time it needs, that Hertz-Mindlin refuses, a step it bounds.
TEST(RunConfigErrors, TheLinearLawsKeysAreCheckedByName) {
  const std::string linear = "[material]\ncontact_law = \"linear\"\n";
  EXPECT_EQ(error_of(minimal + linear),
            "'material.contact_time' must be > 0 with material.contact_law = \"linear\" (the "
            "duration of a normal impact, in s)");
  EXPECT_EQ(error_of(minimal + linear + "contact_time = 1e-4\n"),
            "'time.dt' = 1e-05 s is too long for 'material.contact_time' = 0.0001 s: at most "
            "contact_time / 20 = 5e-06 s");
  EXPECT_EQ(error_of(minimal + linear + "contact_time = 3e-4\n"), "");
  EXPECT_EQ(error_of(minimal + "[material]\ncontact_time = 3e-4\n"),
            "'material.contact_time' applies to material.contact_law = \"linear\" only");
  EXPECT_NE(error_of(minimal + "[material]\ncontact_law = \"hooke\"\n")
                .find("'material.contact_law' must be \"hertz_mindlin\" or \"linear\""),
            std::string::npos);
}

// The rolling resistance's keys: mu_r and its damping ratio within [0, 1], by name.
TEST(RunConfigErrors, TheRollingResistancesKeysAreCheckedByName) {
  EXPECT_EQ(error_of(minimal + "[material]\nrolling_friction = 0.1\nrolling_damping = 0.5\n"), "");
  for (const auto &[line, named] :
       {std::pair{"rolling_friction = -0.1", "'material.rolling_friction' must lie in [0, 1]"},
        {"rolling_friction = 1.5", "'material.rolling_friction' must lie in [0, 1]"},
        {"rolling_damping = 2", "'material.rolling_damping' must lie in [0, 1]"},
        {"rolling_friction = \"high\"", "'material.rolling_friction'"}})
    EXPECT_NE(error_of(minimal + "[material]\n" + line + "\n").find(named), std::string::npos)
        << line;
}

TEST(RunConfigErrors, SectionThatIsNotATableIsRefused) {
  EXPECT_EQ(error_of("gravity = [0, 0, -9.81]\n" + minimal),
            "'gravity' must be a table (a [gravity] section)");
}

struct Case {
  std::vector<std::string> overrides;
  std::vector<std::string> expected;  // substrings of the message
};

void expect_errors(const std::vector<Case> &cases) {
  for (const Case &c : cases) {
    const std::string message = error_of(minimal, c.overrides);
    SCOPED_TRACE(c.overrides.front());
    EXPECT_FALSE(message.empty());
    for (const std::string &s : c.expected) EXPECT_TRUE(contains(message, s));
  }
}

TEST(RunConfigErrors, WrongTypesNameTheKeyAndTheExpectedType) {
  expect_errors({
      {{"material.young=\"abc\""}, {"'material.young' must be a number", "string \"abc\""}},
      {{"material.friction=true"}, {"'material.friction' must be a number", "boolean"}},
      {{"domain.x=[0, 1, 2]"}, {"'domain.x' must be an array of 2 numbers [lo, hi]", "3 elem"}},
      {{"domain.y=0.5"}, {"'domain.y' must be an array of 2 numbers", "floating-point 0.5"}},
      {{"domain.z=[0, \"a\"]"}, {"'domain.z' element 1 must be a number"}},
      {{"gravity.g=[0, -9.81]"}, {"'gravity.g' must be an array of 3 numbers [gx, gy, gz]"}},
      {{"time.steps=1.5"}, {"'time.steps' must be an integer", "floating-point 1.5"}},
      {{"time.steps=\"10\""}, {"'time.steps' must be an integer", "string"}},
      {{"output.series_every=2.0"}, {"'output.series_every' must be an integer"}},
      {{"particles.file=3"}, {"'particles.file' must be a string", "integer 3"}},
  });
}

TEST(RunConfigErrors, MissingRequiredKeysAreNamed) {
  EXPECT_EQ(error_of("[time]\nsteps = 1\n[particles]\nfile = \"s.csv\"\n"),
            "missing required section [domain] (with key 'domain.x': an array of 2 numbers "
            "[lo, hi])");
  const std::string no_x = "[domain]\ny = [0, 1]\nz = [0, 1]\n[time]\nsteps = 1\n"
                           "[particles]\nfile = \"s.csv\"\n";
  EXPECT_EQ(error_of(no_x), "missing required key 'domain.x' (an array of 2 numbers [lo, hi])");
  EXPECT_EQ(error_of(""), "missing required section [domain] (with key 'domain.x': an array of "
                          "2 numbers [lo, hi])");
  const std::string no_z = "[domain]\nx = [0, 1]\ny = [0, 1]\n[time]\nsteps = 1\n"
                           "[particles]\nfile = \"s.csv\"\n";
  EXPECT_TRUE(contains(error_of(no_z), "missing required key 'domain.z'"));
  const std::string no_steps =
      "[domain]\nx = [0, 1]\ny = [0, 1]\nz = [0, 1]\n[particles]\nfile = \"s.csv\"\n";
  EXPECT_EQ(error_of(no_steps),
            "missing required section [time] (with key 'time.steps': an integer)");
  EXPECT_EQ(error_of(no_steps + "[time]\ndt = 1e-5\n"),
            "missing required key 'time.steps' (an integer)");
  const std::string no_file = "[domain]\nx = [0, 1]\ny = [0, 1]\nz = [0, 1]\n[time]\nsteps = 1\n";
  EXPECT_EQ(error_of(no_file),
            "missing required section [particles] (with key 'particles.file': a string)");
  EXPECT_EQ(error_of(no_file + "[particles]\n"),
            "missing required key 'particles.file' (a string)");
  EXPECT_TRUE(contains(error_of(minimal, {"particles.file=\"\""}), "'particles.file'"));
}

TEST(RunConfigErrors, OutOfRangeValuesNameTheKeyAndTheValue) {
  expect_errors({
      {{"domain.x=[0.1, 0]"}, {"'domain.x'", "lo < hi", "[0.1, 0]"}},
      {{"domain.y=[0.02, 0.02]"}, {"'domain.y'", "[0.02, 0.02]"}},
      {{"domain.z=[1, -1]"}, {"'domain.z'", "[1, -1]"}},
      {{"time.dt=0"}, {"'time.dt' must be > 0, got 0"}},
      {{"time.dt=-1e-6"}, {"'time.dt' must be > 0, got -1e-06"}},
      {{"time.steps=-1"}, {"'time.steps' must be >= 0, got -1"}},
      {{"material.diameter=0"}, {"'material.diameter' must be > 0, got 0"}},
      {{"material.density=-2500"}, {"'material.density' must be > 0, got -2500"}},
      {{"material.young=0"}, {"'material.young' must be > 0, got 0"}},
      {{"material.poisson=0.5"}, {"'material.poisson'", "(-1, 0.5)", "got 0.5"}},
      {{"material.poisson=-1"}, {"'material.poisson'", "got -1"}},
      {{"material.restitution=0"}, {"'material.restitution'", "(0, 1]", "got 0"}},
      {{"material.restitution=1.01"}, {"'material.restitution'", "got 1.01"}},
      {{"material.friction=-0.1"}, {"'material.friction' must be >= 0, got -0.1"}},
      {{"neighbor.skin=-1e-4"}, {"'neighbor.skin' must be >= 0, got -0.0001"}},
      {{"output.series_every=0"}, {"'output.series_every' must be > 0, got 0"}},
  });
}

TEST(RunConfigErrors, NonFiniteNumbersAreRefused) {
  expect_errors({
      {{"material.young=inf"}, {"'material.young' must be a finite number, got inf"}},
      {{"time.dt=nan"}, {"'time.dt' must be a finite number, got nan"}},
      {{"gravity.g=[0, 0, -inf]"}, {"'gravity.g' element 2 must be a finite number, got -inf"}},
  });
}

TEST(RunConfig, BoundaryValuesInsideTheRangesAreAccepted) {
  const RunConfig c = parse_run_config(
      minimal, "/base",
      {"material.restitution=1", "material.friction=0", "time.steps=0", "material.poisson=-0.5"});
  EXPECT_EQ(c.material.restitution, 1.0);
  EXPECT_EQ(c.material.friction, 0.0);
  EXPECT_EQ(c.time.steps, 0);
  EXPECT_NO_THROW(parse_run_config(minimal, "/base", {"material.poisson=0.499"}));
  // An auxetic grain is stiffer in shear, so it needs a shorter step.
  EXPECT_NO_THROW(parse_run_config(minimal, "/base", {"material.poisson=-0.99", "time.dt=1e-6"}));
}

TEST(RunConfigErrors, TimeStepAboveAFifthOfTheRayleighTimeIsRefused) {
  const double t_r = rayleigh_time(Material{});
  const std::string message = error_of(minimal, {"time.dt=5e-5"});
  EXPECT_TRUE(contains(message, "'time.dt' = 5e-05 s"));
  EXPECT_TRUE(contains(message, fmt::format("{:.4g}", t_r)));
  EXPECT_TRUE(contains(message, fmt::format("{:.4g}", 0.2 * t_r)));
  EXPECT_NO_THROW(parse_run_config(minimal, "/base", {fmt::format("time.dt={}", 0.19 * t_r)}));
  // The bound follows the configured material: a 100x stiffer grain needs a 10x shorter step.
  EXPECT_TRUE(contains(error_of(minimal, {"material.young=5e8"}), "'time.dt' = 1e-05 s"));
}

TEST(RunConfig, SkinOfZeroOrAbsentResolvesToATenthOfTheDiameter) {
  EXPECT_EQ(parse_run_config(minimal, "/base", {"material.diameter=2e-3"}).neighbor.skin,
            0.1 * 2e-3);
  EXPECT_EQ(parse_run_config(minimal, "/base", {"neighbor.skin=0"}).neighbor.skin,
            0.1 * Material{}.diameter);
  EXPECT_EQ(parse_run_config(minimal, "/base", {"neighbor.skin=4e-4"}).neighbor.skin, 4e-4);
}

TEST(RunConfig, BottomWallVelocityDefaultsToRest) {
  const RunConfig c = parse_run_config(minimal + "[bottom_wall]\nz = 0.0\n", "/base");
  ASSERT_TRUE(c.bottom_wall.has_value());
  EXPECT_EQ(c.bottom_wall->z, 0.0);
  EXPECT_EQ(c.bottom_wall->velocity, (std::array<double, 3>{0, 0, 0}));
}

TEST(RunConfigErrors, BottomWallIsCheckedAgainstTheDomain) {
  EXPECT_EQ(error_of(minimal + "[bottom_wall]\nvelocity = [0.1, 0, 0]\n"),
            "missing required key 'bottom_wall.z' (a number)");
  EXPECT_TRUE(contains(error_of(minimal + "[bottom_wall]\nz = 0.0\nvelocity = [0.1, 0, 0.01]\n"),
                       "'bottom_wall.velocity'"));
  EXPECT_TRUE(contains(error_of(minimal + "[bottom_wall]\nz = -0.01\n"),
                       "'bottom_wall.z' = -0.01 lies outside the domain z range [0, 0.2)"));
  EXPECT_TRUE(contains(error_of(minimal + "[bottom_wall]\nz = 0.2\n"), "'bottom_wall.z'"));
}

TEST(RunConfigErrors, CylinderNeedsBothKeysAPositiveDiameterAndItsAxisInTheDomain) {
  EXPECT_EQ(error_of(minimal + "[cylinder]\ncenter = [0.05, 0.1]\n"),
            "missing required key 'cylinder.diameter' (a number)");
  EXPECT_TRUE(contains(error_of(minimal + "[cylinder]\ndiameter = 0.005\n"),
                       "missing required key 'cylinder.center'"));
  EXPECT_EQ(error_of(minimal + "[cylinder]\ncenter = [0.05, 0.1]\ndiameter = 0\n"),
            "'cylinder.diameter' must be > 0, got 0");
  EXPECT_TRUE(contains(error_of(minimal + "[cylinder]\ncenter = [0.15, 0.1]\ndiameter = 0.005\n"),
                       "'cylinder.center' x = 0.15 lies outside the domain x range [0, 0.1]"));
  EXPECT_TRUE(contains(error_of(minimal + "[cylinder]\ncenter = [0.05, 0.25]\ndiameter = 0.005\n"),
                       "'cylinder.center' z = 0.25 lies outside the domain z range (0, 0.2)"));
}

TEST(RunConfigErrors, CylinderMustLieWhollyInTheDomainAboveTheWallAndFitThePeriod) {
  // minimal: x [0, 0.1], z [0, 0.2], grains of 1.5 mm.
  const std::string cyl = "[cylinder]\ncenter = [0.05, 0.1]\ndiameter = 0.01\n";
  EXPECT_EQ(error_of(minimal + cyl), "");
  EXPECT_EQ(error_of(minimal + cyl, {"cylinder.center=[0.05, 0.004]"}),
            "'cylinder' of diameter 0.01 at z = 0.004 reaches outside the domain z range [0, 0.2]");
  EXPECT_EQ(error_of(minimal + cyl, {"cylinder.center=[0.05, 0.197]"}),
            "'cylinder' of diameter 0.01 at z = 0.197 reaches outside the domain z range [0, 0.2]");
  EXPECT_EQ(
      error_of(minimal + cyl + "[bottom_wall]\nz = 0.02\n", {"cylinder.center=[0.05, 0.024]"}),
      "'cylinder' of diameter 0.01 at z = 0.024 cuts the bottom wall at z = 0.02");
  EXPECT_TRUE(contains(error_of(minimal + cyl, {"cylinder.diameter=0.0990"}),
                       "'cylinder.diameter' = 0.099 m does not fit the periodic domain"));
  EXPECT_TRUE(contains(error_of(minimal + cyl, {"cylinder.diameter=0.0990"}), "Lx = 0.1 m"));
  EXPECT_EQ(error_of(minimal + cyl, {"cylinder.diameter=0.098"}), "");
}

// Every size, count and interval that must be positive, through an override of each.
TEST(RunConfigErrors, ZeroAndNegativeSizesAndIntervalsAreRefused) {
  const std::string cyl = "[cylinder]\ncenter = [0.05, 0.1]\ndiameter = 0.01\n";
  for (const auto &[ov, expected] : std::vector<std::pair<std::string, std::string>>{
           {"material.diameter=-1e-3", "'material.diameter' must be > 0, got -0.001"},
           {"time.dt=0.0", "'time.dt' must be > 0, got 0"},
           {"output.series_every=-5", "'output.series_every' must be > 0, got -5"},
           {"cylinder.diameter=-0.01", "'cylinder.diameter' must be > 0, got -0.01"},
           {"domain.x=[0.1, 0.1]", "'domain.x' must have lo < hi, got [0.1, 0.1]"},
       }) {
    SCOPED_TRACE(ov);
    EXPECT_EQ(error_of(minimal + cyl, {ov}), expected);
  }
}

TEST(RunConfigErrors, WrongTypesInEverySectionNameTheKey) {
  const std::string cyl = "[cylinder]\ncenter = [0.05, 0.1]\ndiameter = 0.01\n";
  for (const auto &[ov, expected] : std::vector<std::pair<std::string, std::string>>{
           {"cylinder.center=[0.05]",
            "'cylinder.center' must be an array of 2 numbers [x, z], got array of 1 element"},
           {"cylinder.diameter=\"5 mm\"",
            "'cylinder.diameter' must be a number, got string \"5 mm\""},
           {"bottom_wall.velocity=[1, 0]",
            "'bottom_wall.velocity' must be an array of 3 numbers [vx, vy, 0], got array of 2 "
            "elements"},
           {"neighbor.skin=[1]", "'neighbor.skin' must be a number, got array of 1 element"},
           {"time.dt=1e-5s", "'time.dt' must be a number, got string \"1e-5s\""},
           {"material.density=2020-01-01", "'material.density' must be a number, got date"},
       }) {
    SCOPED_TRACE(ov);
    EXPECT_EQ(error_of(minimal + cyl + "[bottom_wall]\nz = 0.0\n", {ov}), expected);
  }
}

TEST(RunConfigOverrides, ValuesAreParsedAsToml) {
  const RunConfig c = parse_run_config(minimal, "/base",
                                       {"time.dt=2e-6", "time.steps=7", "gravity.g=[0, 0, -1.5]",
                                        "particles.file=\"q d.csv\"", " output.series_every = 3 "});
  EXPECT_EQ(c.time.dt, 2e-6);
  EXPECT_EQ(c.time.steps, 7);
  EXPECT_EQ(c.gravity.g, (std::array<double, 3>{0, 0, -1.5}));
  EXPECT_EQ(c.particles.file, fs::path("/base/q d.csv"));
  EXPECT_EQ(c.output.series_every, 3);
}

TEST(RunConfigOverrides, AValueThatIsNotTomlIsTakenAsAString) {
  EXPECT_EQ(parse_run_config(minimal, "/base", {"particles.file=other/s=1.csv"}).particles.file,
            fs::path("/base/other/s=1.csv"));
}

TEST(RunConfigOverrides, LaterOverridesWinAndCanCreateOptionalSections) {
  const RunConfig c = parse_run_config(minimal, "/base",
                                       {"time.steps=1", "time.steps=2", "bottom_wall.z=0.001",
                                        "cylinder.center=[0.05, 0.1]", "cylinder.diameter=0.004"});
  EXPECT_EQ(c.time.steps, 2);
  ASSERT_TRUE(c.bottom_wall.has_value());
  EXPECT_EQ(c.bottom_wall->z, 0.001);
  ASSERT_TRUE(c.cylinder.has_value());
  EXPECT_EQ(c.cylinder->diameter, 0.004);
}

TEST(RunConfigOverrides, OverridesAreValidated) {
  EXPECT_EQ(error_of(minimal, {"time.dt=0"}), "'time.dt' must be > 0, got 0");
  EXPECT_TRUE(contains(error_of(minimal, {"cylinder.diameter=0.004"}),
                       "missing required key 'cylinder.center'"));
}

TEST(RunConfigOverrides, UnknownKeysAreRefusedWithASuggestion) {
  EXPECT_EQ(error_of(minimal, {"material.youngs=1e6"}),
            "unknown key 'material.youngs' in override 'material.youngs=1e6' (did you mean "
            "'material.young'?)");
  EXPECT_EQ(error_of(minimal, {"materal.young=1e6"}),
            "unknown section [materal] in override 'materal.young=1e6' (did you mean "
            "'material'?)");
}

TEST(RunConfigOverrides, MalformedOverridesAreNamed) {
  for (const std::string ov : {"time.dt", "dt=1e-5", ".dt=1e-5", "time.=1", "=3"}) {
    SCOPED_TRACE(ov);
    EXPECT_EQ(error_of(minimal, {ov}),
              fmt::format("malformed override '{}': expected section.key=value", ov));
  }
}

TEST(RunConfigPaths, ParticlesFileResolvesAgainstTheBaseFolder) {
  EXPECT_EQ(parse_run_config(minimal, "/base/run", {"particles.file=\"./a/../b/./s.csv\""})
                .particles.file,
            fs::path("/base/run/b/s.csv"));
  EXPECT_EQ(parse_run_config(minimal, "/base/run", {"particles.file=\"../s.csv\""}).particles.file,
            fs::path("/base/s.csv"));
  EXPECT_EQ(parse_run_config(minimal, "/base", {"particles.file=\"/data/s.csv\""}).particles.file,
            fs::path("/data/s.csv"));
}

TEST(RunConfigPaths, ARelativeBaseFolderGivesAnAbsolutePath) {
  const fs::path p = parse_run_config(minimal, "runs/a").particles.file;
  EXPECT_TRUE(p.is_absolute());
  EXPECT_EQ(p, (fs::current_path() / "runs/a/state.csv").lexically_normal());
}

TEST(RunConfigPaths, LoadResolvesAgainstTheConfigFilesFolder) {
  const TempDir dir;
  const fs::path file = dir.path() / "cases" / "run.toml";
  write_text(file, minimal);
  EXPECT_EQ(load_run_config(file).particles.file, dir.path() / "cases" / "state.csv");
  EXPECT_EQ(load_run_config(file, {"particles.file=\"../data/s.csv\""}).particles.file,
            dir.path() / "data" / "s.csv");
}

TEST(RunConfigErrors, MissingConfigFileIsNamed) {
  const TempDir dir;
  const fs::path file = dir.path() / "absent.toml";
  try {
    load_run_config(file);
    FAIL() << "no error for a missing file";
  } catch (const InputError &e) {
    EXPECT_EQ(std::string(e.what()), fmt::format("config file '{}' not found", file.string()));
  }
}

TEST(RunConfigErrors, SyntaxErrorsGiveFileLineAndColumn) {
  const TempDir dir;
  const fs::path file = dir.path() / "bad.toml";
  write_text(file, "[domain]\nx = [0, 0.1]\ny = [0, 0.1\n");
  try {
    load_run_config(file);
    FAIL() << "no error for a syntax error";
  } catch (const InputError &e) {
    EXPECT_TRUE(contains(std::string(e.what()), file.string() + ":3:"));
    EXPECT_TRUE(contains(std::string(e.what()), "TOML syntax error"));
  }
  EXPECT_TRUE(contains(error_of("[time]\nsteps = = 3\n"), "<config>:2:"));
}

// toml++ 3.3 reaches __builtin_unreachable when it asks whether some code points (U+00A1..U+0499
// among them) are whitespace; parse_toml keeps them away from it without changing any value.
TEST(RunConfigUnicode, NonAsciiTextInCommentsAndStringsKeepsItsValue) {
  const std::string domain = "[domain]\nx = [0, 1]\ny = [0, 1]\nz = [0, 1]\n[time]\nsteps = 1\n";
  const RunConfig a =
      parse_run_config("# physics \u00a7 3, \u03c1*g/\u03c1g \u2200\n" + domain +
                           "[particles] # \u00e9\nfile = \"donn\u00e9es \u00a7 \u2200.csv\"\n",
                       "/base");
  EXPECT_EQ(a.particles.file, fs::path("/base/donn\u00e9es \u00a7 \u2200.csv"));
  // After a line-ending backslash of a multi-line string, where toml++ tests for whitespace.
  const RunConfig b =
      parse_run_config(domain + "[particles]\nfile = \"\"\"a/\\\n   \u00a7b.csv\"\"\"\n", "/base");
  EXPECT_EQ(b.particles.file, fs::path("/base/a/\u00a7b.csv"));
  // Literal strings keep code points outside toml++'s broken table.
  EXPECT_EQ(parse_run_config(domain + "[particles]\nfile = '\u2200.csv'\n", "/base").particles.file,
            fs::path("/base/\u2200.csv"));
  // Overrides: a bare word or a TOML string.
  EXPECT_EQ(parse_run_config(minimal, "/base", {"particles.file=\u00e9.csv"}).particles.file,
            fs::path("/base/\u00e9.csv"));
  EXPECT_EQ(parse_run_config(minimal, "/base", {"particles.file=\"\u00a7.csv\""}).particles.file,
            fs::path("/base/\u00a7.csv"));
}

TEST(RunConfigUnicode, NonAsciiWhereTomlHasNoneIsASyntaxErrorWithItsPlace) {
  EXPECT_EQ(error_of("[time]\nsteps = 1\u00e9\n"),
            "<config>:2:10: TOML syntax error: unexpected non-ASCII character outside a string "
            "or comment");
  EXPECT_EQ(error_of("\ufedf = 1\n"), "<config>:1:1: TOML syntax error: unexpected non-ASCII "
                                      "character outside a string or comment");
  EXPECT_EQ(error_of("a = \"\\\u00e9\"\n"),
            "<config>:1:7: TOML syntax error: invalid escape sequence (escapes are \\b \\t \\n "
            "\\f \\r \\\" \\\\ \\uXXXX \\UXXXXXXXX)");
  EXPECT_EQ(error_of(minimal + "[output]\nx = 'caf\u00e9'\n"),
            "<config>:12:9: TOML syntax error: U+00E9 in a 'literal string' is not supported by "
            "this build's TOML parser (toml++ 3.3); write the string in double quotes with "
            "\\u00E9");
}

TEST(RunConfigToml, FullConfigRoundTrips) {
  const RunConfig c = parse_run_config(full, "/base");
  const std::string text = to_toml(c);
  const RunConfig back = parse_run_config(text, "/");
  expect_same(c, back);
  EXPECT_EQ(to_toml(back), text);
}

TEST(RunConfigToml, AbsentOptionalSectionsStayAbsent) {
  const RunConfig c = parse_run_config(minimal, "/base");
  const std::string text = to_toml(c);
  EXPECT_FALSE(contains(text, "[bottom_wall]"));
  EXPECT_FALSE(contains(text, "[cylinder]"));
  // Resolved values are written, not the defaults' markers.
  EXPECT_TRUE(contains(text, fmt::format("skin = {}", 0.1 * Material{}.diameter)));
  EXPECT_TRUE(contains(text, "density = 2500.0\n"));
  EXPECT_TRUE(contains(text, "every = 1000\n"));
  expect_same(c, parse_run_config(text, "/"));
}

TEST(RunConfigToml, EveryBitOfEveryDoubleSurvives) {
  RunConfig c = parse_run_config(minimal, "/base");
  c.domain.x = {1.0 / 3.0, 0.7000000000000001};
  c.domain.z = {-1e-300, 123456.78901234567};
  c.material.diameter = 1.2345678901234567e-3;
  c.material.poisson = 0.30000000000000004;
  c.time.dt = 3.3333333333333333e-6;
  c.gravity.g = {5e-324, -0.0, -9.8100000000000005};
  c.neighbor.skin = 1.0 / 7.0 * 1e-3;
  c.particles.file = "/data/we\"ird\\name\tx.csv";
  const RunConfig back = parse_run_config(to_toml(c), "/");
  expect_same(c, back);
  EXPECT_TRUE(std::signbit(back.gravity.g[1]));
}

} // namespace
} // namespace granlift
