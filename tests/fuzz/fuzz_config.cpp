// libFuzzer target: the run and the study config parsers (io/config, io/study_config) on any
// text. Lines "#set section.key=value" (TOML comments, so the parse does not see them) also go
// in as --set overrides. Each input ends in a config or an InputError; anything else is a bug:
// a crash or sanitizer report, another exception (libFuzzer reports it as a crash), or a
// resolved config (config.resolved.toml) that does not read back to itself.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "granlift/io/config.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/study_config.hpp"

namespace {

std::vector<std::string> overrides_of(std::string_view text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos)
      end = text.size();
    const std::string_view line = text.substr(start, end - start);
    if (line.starts_with("#set "))
      out.emplace_back(line.substr(5));
    start = end + 1;
  }
  return out;
}

[[noreturn]] void fail(const char *what, const std::string &a, const std::string &b = {}) {
  std::fprintf(stderr, "fuzz_config: %s\n--- first ---\n%s\n--- second ---\n%s\n", what, a.c_str(),
               b.c_str());
  std::abort();
}

template <class Parse> void check_round_trip(const std::string &resolved, Parse parse) {
  std::string again;
  try {
    again = to_toml(parse(resolved));
  } catch (const granlift::InputError &e) {
    fail("the resolved config does not read back", resolved, e.what());
  }
  if (again != resolved)
    fail("the resolved config reads back to another config", resolved, again);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::string text(reinterpret_cast<const char *>(data), size);
  const std::vector<std::string> overrides = overrides_of(text);
  try {
    const granlift::RunConfig c = granlift::parse_run_config(text, "/fuzz", overrides);
    check_round_trip(to_toml(c), [](const std::string &t) {
      return granlift::parse_run_config(t, "/elsewhere");
    });
  } catch (const granlift::InputError &) {
  }
  try {
    const granlift::StudyConfig c = granlift::parse_study_config(text, "/fuzz", overrides);
    check_round_trip(to_toml(c), [](const std::string &t) {
      return granlift::parse_study_config(t, "/elsewhere");
    });
  } catch (const granlift::InputError &) {
  }
  return 0;
}
