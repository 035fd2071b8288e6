// The campaign file (io/campaign_config.hpp): the product and the explicit cases, the campaign's
// own keys (h_tilde_over_D per mode, box_D), readable unique names; and every error named.
#include <cmath>
#include <numbers>
#include <string>

#include <map>

#include <gtest/gtest.h>

#include "granlift/io/campaign_config.hpp"
#include "granlift/io/errors.hpp"

namespace granlift {
namespace {

namespace fs = std::filesystem;

// The smoke campaign's base (tiny box, D/d = 3.3, lid mode, h/D = 2) sits in configs/campaigns.
const fs::path kDir = GRANLIFT_SOURCE_DIR "/configs/campaigns";

CampaignConfig parse(const std::string &body) {
  return parse_campaign("[campaign]\nbase = \"smoke_base.toml\"\n" + body, kDir, "c.toml");
}

std::string error_of(const std::string &text) {
  try {
    parse_campaign(text, kDir, "c.toml");
  } catch (const InputError &e) {
    return e.what();
  }
  return "(no error)";
}

std::string error_of_body(const std::string &body) {
  return error_of("[campaign]\nbase = \"smoke_base.toml\"\n" + body);
}

bool contains(const std::string &s, const std::string &part) {
  return s.find(part) != std::string::npos;
}

TEST(CampaignConfig, TheProductAndTheCasesGiveEveryCaseOnceWithReadableNames) {
  const CampaignConfig cc = parse("seeds = [1, 2]\n[vary]\nstudy.mode = [\"free_surface\", "
                                  "\"lid\"]\nstudy.U0 = [0.01, 0.02]\n[[case]]\nname = \"deep\"\n"
                                  "study.mode = \"lid_no_gravity\"\nstudy.h_tilde_over_D = 8\n");
  ASSERT_EQ(cc.cases.size(), 2u * 2u * 2u + 1u);
  EXPECT_EQ(cc.name, "c");
  // Keys in sorted order, the seed last: the last key varies fastest.
  EXPECT_EQ(cc.cases[0].name, "free_surface-Dd3.3-h2-s1-U00.01");
  EXPECT_EQ(cc.cases[1].name, "free_surface-Dd3.3-h2-s2-U00.01");
  EXPECT_EQ(cc.cases[2].name, "lid-Dd3.3-h28.4-s1-U00.01");  // the base's 100 rho_g lid
  EXPECT_EQ(cc.cases[4].name, "free_surface-Dd3.3-h2-s1-U00.02");
  EXPECT_EQ(cc.cases[1].config.study.seed, 2u);
  EXPECT_DOUBLE_EQ(cc.cases[4].config.study.U0, 0.02);
  EXPECT_EQ(cc.cases[2].config.study.mode, StudyMode::lid);
  EXPECT_EQ(cc.cases.back().name, "deep");
  EXPECT_EQ(cc.cases.back().config.study.mode, StudyMode::lid_no_gravity);
  EXPECT_EQ(cc.varied_keys,
            (std::vector<std::string>{"study.U0", "study.mode", "study.seed",
                                      "study.h_tilde_over_D"}));
  EXPECT_EQ(cc.cases[0].values[1], (std::pair<std::string, std::string>{"study.mode",
                                                                        "free_surface"}));
}

// Every campaign shipped in configs/campaigns expands into valid study configs; the gap
// campaign's ingredients reach their cases.
TEST(CampaignConfig, EveryShippedCampaignLoads) {
  int campaigns = 0;
  for (const auto &e : fs::directory_iterator(kDir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".toml" || name.find("_base") != std::string::npos)
      continue;
    ++campaigns;
    try {
      const CampaignConfig cc = load_campaign(e.path());
      EXPECT_FALSE(cc.cases.empty()) << name;
      // Each case's config.toml, as the campaign writes it, reads back to the same config
      // (but for the header line naming where it came from).
      for (const CampaignCase &c : cc.cases) {
        const std::string text = to_toml(c.config);
        const std::string back = to_toml(parse_study_config(text, "/b"));
        const auto body = [](const std::string &t) { return t.substr(t.find("\n\n[study]")); };
        EXPECT_EQ(body(back), body(text)) << name << " " << c.name;
      }
    } catch (const InputError &err) {
      ADD_FAILURE() << name << ": " << err.what();
    }
  }
  EXPECT_GE(campaigns, 4);
  // The gap study: every case on the geometry with 12 D of grains above the axis, each
  // ingredient as the file says (docs/gap.md's table).
  const CampaignConfig gap = load_campaign(kDir / "gap.toml");
  ASSERT_EQ(gap.cases.size(), 38u);
  int stiff = 0, sizes = 0, dense = 0, dense_mid = 0, linear = 0, baseline = 0;
  std::map<double, int> rolling;
  for (const CampaignCase &c : gap.cases) {
    EXPECT_EQ(c.config.study.depth_over_D, 12) << c.name;
    stiff += c.config.material.young == 5e7 && c.config.time.dt < 3.2e-6;
    sizes += c.config.study.size_distribution == SizeLaw::truncated_normal;
    dense += c.config.study.pour_friction == 0.0;
    dense_mid += c.config.study.pour_friction == 0.2;
    linear += c.config.material.law == ContactLaw::linear && c.config.material.contact_time == 3e-4;
    rolling[c.config.material.rolling_friction] += 1;
    baseline += c.name.rfind("baseline-", 0) == 0 && c.config.material == Material{};
  }
  EXPECT_EQ(stiff, 2);
  EXPECT_EQ(sizes, 4);
  EXPECT_EQ(dense, 2);
  EXPECT_EQ(dense_mid, 2);
  EXPECT_EQ(linear, 4);
  EXPECT_EQ(baseline, 6);
  EXPECT_EQ(rolling[0.05], 2);
  EXPECT_EQ(rolling[0.1], 6);
  EXPECT_EQ(rolling[0.2], 2);
}

TEST(CampaignConfig, OneProductPerVaryTable) {
  const CampaignConfig cc =
      parse("seeds = [1, 2]\n[[vary]]\nstudy.mode = [\"free_surface\"]\n"
            "study.h_tilde_over_D = [2, 3]\n[[vary]]\nstudy.mode = [\"lid\", \"lid_no_gravity\"]\n"
            "study.h_tilde_over_D = [4]\n");
  ASSERT_EQ(cc.cases.size(), 2u * 2u + 2u * 2u);
  EXPECT_EQ(cc.cases[0].name, "free_surface-Dd3.3-h2-s1");
  EXPECT_EQ(cc.cases[3].name, "free_surface-Dd3.3-h3-s2");
  EXPECT_EQ(cc.cases[4].name, "lid-Dd3.3-h4-s1");
  EXPECT_EQ(cc.cases[7].name, "lid_no_gravity-Dd3.3-h4-s2");
  EXPECT_EQ(cc.varied_keys,
            (std::vector<std::string>{"study.h_tilde_over_D", "study.mode", "study.seed"}));
  EXPECT_TRUE(contains(error_of_body("[[vary]]\nstudy.U0 = [0.01]\n[[vary]]\nstudy.U0 = []\n"),
                       "'vary[2].study.U0' is an empty list"));
}

TEST(CampaignConfig, EffectiveDepthSetsTheDepthOrTheLidAsTheModeNeeds) {
  const CampaignConfig cc = parse("[vary]\nstudy.mode = [\"free_surface\", \"lid\", "
                                  "\"lid_no_gravity\"]\nstudy.h_tilde_over_D = [16]\n"
                                  "study.box_d = [[10, 4, 70]]\n");
  ASSERT_EQ(cc.cases.size(), 3u);
  // h~ = h + (pi d / 6) rho*_g / (0.6 rho_g): per unit of the ratio, pi / 6 / 0.6 / 3.3 D.
  const double per_ratio = std::numbers::pi / 6.0 / 0.6 / 3.3;
  const StudySection &fs = cc.cases[0].config.study, &lid = cc.cases[1].config.study,
                     &ng = cc.cases[2].config.study;
  EXPECT_DOUBLE_EQ(fs.depth_over_D, 16.0);
  EXPECT_DOUBLE_EQ(lid.depth_over_D, 2.0);
  EXPECT_NEAR(lid.lid_density_ratio, (16.0 - 2.0) / per_ratio, 1e-9);
  EXPECT_NEAR(ng.lid_density_ratio, 16.0 / per_ratio, 1e-9);
  EXPECT_NEAR(ng.lid_density_ratio, 60.5, 0.05) << "the paper's preset for h~/D = 16";
  for (const CampaignCase &c : cc.cases) {
    EXPECT_DOUBLE_EQ(c.h_tilde_over_D, 16.0);
    EXPECT_NEAR(nominal_h_tilde_over_D(c.config), 16.0, 1e-9) << c.name;
    EXPECT_EQ(c.name.substr(c.name.find("-Dd")), "-Dd3.3-h16-s3") << "only the keys that tell "
                                                                      "cases apart";
  }
}

TEST(CampaignConfig, ABoxInCylinderDiametersGrowsWithTheCylinder) {
  const CampaignConfig cc =
      parse("[vary]\nstudy.D_over_d = [3.3, 5]\nstudy.box_D = [[12, 1.5, 9]]\n"
            "study.depth_over_D = [3]\n");
  ASSERT_EQ(cc.cases.size(), 2u);
  EXPECT_EQ(cc.cases[0].config.study.box_d, (std::array<double, 3>{40, 5, 30}));  // 39.6, 4.95, 29.7
  EXPECT_EQ(cc.cases[1].config.study.box_d, (std::array<double, 3>{60, 8, 45}));  // 7.5 -> 8
  EXPECT_EQ(cc.cases[1].name, "lid-Dd5-h20.5-s3");  // the base's lid over 3 D of grains
}

TEST(CampaignConfig, ErrorsNameTheFileTheKeyAndTheCase) {
  // Unknown keys, with the nearest one suggested; unknown sections.
  EXPECT_TRUE(contains(error_of("[campaign]\nbasee = \"smoke_base.toml\"\n"),
                       "c.toml: unknown key 'campaign.basee' (did you mean 'campaign.base'?)"));
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.U00 = [0.01]\n"), "unknown key 'study.U00'"));
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.U00 = [0.01]\n"), "case 1 of the product"));
  EXPECT_TRUE(contains(error_of_body("[varry]\nstudy.U0 = [0.01]\n"),
                       "unknown section [varry] (did you mean [vary]?)"));
  // A value where a list belongs, and a list where a value belongs.
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.U0 = 0.01\n"),
                       "'vary.study.U0' must be a list of values, got floating-point 0.01"));
  const std::string list = error_of_body("[[case]]\nstudy.U0 = [0.01, 0.02]\n");
  EXPECT_TRUE(contains(list, "[[case]] 1")) << list;
  EXPECT_TRUE(contains(list, "'study.U0'")) << list;
  // An empty product; no cases at all.
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.U0 = []\nstudy.seed = [1, 2]\n"),
                       "'vary.study.U0' is an empty list: the product has no cases"));
  EXPECT_TRUE(contains(error_of_body(""), "no cases"));
  // Two cases with one name: given twice, or the same case twice.
  EXPECT_TRUE(contains(error_of_body("[[case]]\nname = \"a\"\nstudy.U0 = 0.01\n[[case]]\nname = "
                                     "\"a\"\nstudy.U0 = 0.02\n"),
                       "two cases are named 'a' (cases 1 and 2)"));
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.U0 = [0.01, 0.01]\n"),
                       "two cases are named 'lid-Dd3.3-h28.4-s3-U00.01'"));
  // The campaign's own keys: a lid h~ below the bed's depth, a bad box.
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.h_tilde_over_D = [1.5]\n"),
                       "is not above the bed's own depth h/D = 2"));
  EXPECT_TRUE(contains(error_of_body("[vary]\nstudy.box_D = [[12, 2]]\n"),
                       "'study.box_D' must be an array of 3 numbers"));
  // The base: missing, or not a study.
  EXPECT_TRUE(contains(error_of("[campaign]\n[vary]\nstudy.U0 = [0.01]\n"), "'campaign.base'"));
  EXPECT_TRUE(contains(error_of("[campaign]\nbase = \"missing.toml\"\nseeds = [1]\n"),
                       "missing.toml"));
  EXPECT_TRUE(contains(error_of_body("seeds = [1, 2.5]\n"),
                       "'campaign.seeds' must be a non-empty list of integers"));
}

} // namespace
} // namespace granlift
