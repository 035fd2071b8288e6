#pragma once
// The keys of the configs as their tables state them (io/config_table.hpp), for `granlift keys`
// and the README's key tables (tests/repository/readme_keys.py checks that they agree).
#include <string>
#include <vector>

namespace granlift {

struct ConfigKey {
  std::string section, key;
  std::string type;     // "number", "integer", "array of numbers", ...
  std::string default_; // `TOML value` (Markdown code), "required", or in words ("0.1 d")
  std::string unit;     // "m", "m/s", "" (none)
  std::string doc;
};

std::vector<ConfigKey> run_config_keys();   // `granlift run CONFIG.toml` (io/config.hpp)
std::vector<ConfigKey> study_config_keys(); // a lift study (io/study_config.hpp)
std::vector<ConfigKey> campaign_config_keys(); // the [campaign] section (io/campaign_config.hpp)

// A Markdown table, one row per key: | key | meaning | unit | default |.
std::string keys_markdown(const std::vector<ConfigKey> &keys);

} // namespace granlift
