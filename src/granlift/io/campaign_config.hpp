#pragma once
// The campaign file (`granlift campaign CAMPAIGN.toml`): a base study config and what varies,
// expanded into named cases, each a complete study config (io/study_config.hpp).
//
//   [campaign]
//   base = "fig8_lid.toml"       # a study config, relative to the campaign file (required)
//   name = "fig8"                # default: the file's stem
//   seeds = [1, 2, 3, 4]         # every case once per seed (study.seed); default: the base's
//
//   [vary]                       # the cartesian product of these lists (any study config key)
//   study.mode = ["free_surface", "lid"]
//   study.h_tilde_over_D = [4, 8, 16]
//
//   ([[vary]] tables instead of [vary]: one product per table, one after the other, the seeds
//   in each; as Fig. 8 varies h~ by the depth in one mode and by the lid in the others)
//
//   [[case]]                     # explicit cases, added to the product (values, not lists)
//   name = "deep"                # optional
//   study.mode = "lid_no_gravity"
//   study.h_tilde_over_D = 16
//
// Two keys are the campaign's own, turned into study keys once the case's mode and sizes are
// known:
//   study.h_tilde_over_D  the effective depth h~/D (docs/physics.md §4.1): free_surface sets
//                         depth_over_D = h~/D; lid sets lid_density_ratio so that
//                         h~ = h + (pi d / 6) rho*_g / (phi rho_g) with the base's h and
//                         phi = 0.6 (the solid fraction of a poured bed; the run measures the
//                         real one); lid_no_gravity sets lid_density_ratio for
//                         h~ = (pi d / 6) rho*_g / (phi rho_g).
//   study.box_D           the box [Lx, Ly, Lz] in cylinder diameters: box_d = box_D D/d,
//                         rounded to whole grain diameters (so the bottom and lid lattices
//                         close over the periodic faces).
// Errors are InputError naming the campaign file, the key and, for a case, its name.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "granlift/io/study_config.hpp"

namespace granlift {

// The solid fraction the campaign assumes to turn h~/D into a lid density.
inline constexpr double kCampaignPhi = 0.6;

struct CampaignCase {
  std::string name;                                       // readable, unique; a folder name
  std::vector<std::pair<std::string, std::string>> values; // varied key -> value (strings bare)
  std::vector<std::string> overrides;                     // "section.key=value" on the base
  StudyConfig config;                                     // the case's whole config
  double h_tilde_over_D = 0;                              // target (or nominal) h~/D
};

struct CampaignConfig {
  std::filesystem::path source;           // the campaign file (absolute)
  std::filesystem::path base;             // the base study config (absolute)
  std::string name;
  std::vector<std::string> varied_keys;   // columns of cases.csv, in order
  std::vector<CampaignCase> cases;        // product first (keys sorted), then [[case]] tables
};

CampaignConfig load_campaign(const std::filesystem::path &file);
// Same, from TOML text; `base` and relative paths resolve against `base_dir`.
CampaignConfig parse_campaign(const std::string &toml_text, const std::filesystem::path &base_dir,
                              const std::string &source = "<campaign>");

// The nominal h~/D of a study config (phi = kCampaignPhi), as the campaign names cases.
double nominal_h_tilde_over_D(const StudyConfig &cfg);

} // namespace granlift
