// The fuzzing seeds and crash reproducers (tests/fuzz/{corpus,crashes}/<target>/) through the
// parsers of this build: each input gives a result or an InputError, nothing else. scripts/fuzz
// replays the same files under the sanitizers; this keeps them checked where clang is absent.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "granlift/core/box.hpp"
#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/study_config.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs_of(const std::string &target) {
  std::vector<fs::path> files;
  for (const char *kind : {"corpus", "crashes"}) {
    const fs::path dir = fs::path(GRANLIFT_SOURCE_DIR) / "tests" / "fuzz" / kind / target;
    if (!fs::is_directory(dir))
      continue;
    for (const auto &e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename().string()[0] != '.')
        files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string text_of(const fs::path &file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// As tests/fuzz/fuzz_config.cpp: lines "#set section.key=value" are overrides.
std::vector<std::string> overrides_of(const std::string &text) {
  std::vector<std::string> out;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("#set ", 0) == 0)
      out.push_back(line.substr(5));
  return out;
}

TEST(FuzzInputs, ConfigSeedsAndReproducersGiveAConfigOrAnInputError) {
  const std::vector<fs::path> files = inputs_of("config");
  EXPECT_GE(files.size(), 5u);
  for (const fs::path &f : files) {
    SCOPED_TRACE(f.filename().string());
    const std::string text = text_of(f);
    try {
      const RunConfig c = parse_run_config(text, "/fuzz", overrides_of(text));
      EXPECT_EQ(to_toml(parse_run_config(to_toml(c), "/elsewhere")), to_toml(c));
    } catch (const InputError &) {
    }
    try {
      const StudyConfig c = parse_study_config(text, "/fuzz", overrides_of(text));
      EXPECT_EQ(to_toml(parse_study_config(to_toml(c), "/elsewhere")), to_toml(c));
    } catch (const InputError &) {
    }
  }
}

TEST(FuzzInputs, CsvSeedsAndReproducersGiveParticlesOrAnInputError) {
  const std::vector<fs::path> files = inputs_of("csv");
  EXPECT_GE(files.size(), 3u);
  for (const fs::path &f : files) {
    SCOPED_TRACE(f.filename().string());
    try {
      const Particles p = parse_particle_csv(text_of(f), f.string());
      EXPECT_EQ(particle_csv_text(parse_particle_csv(particle_csv_text(p))), particle_csv_text(p));
      check_particles_in_box(p, make_box(0.01, 0.01, 0.01));
    } catch (const InputError &) {
    }
  }
}

} // namespace
} // namespace granlift
