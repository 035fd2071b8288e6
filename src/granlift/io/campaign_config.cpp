#include "granlift/io/campaign_config.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "granlift/io/config_table.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/suggest.hpp"
#include "granlift/io/toml_util.hpp"

namespace granlift {

namespace fs = std::filesystem;

namespace {

using detail::format_double;
using detail::format_string;

constexpr std::string_view kSections[] = {"campaign", "vary", "case"};

// The [campaign] section, from its field table (config_table.hpp).
struct CampaignSection {
  fs::path base;
  std::string name;
  std::vector<std::int64_t> seeds;
  std::string description;
};
struct CampaignFile {
  CampaignSection campaign;
};

const detail::Sections<CampaignFile> &sections() {
  using detail::field;
  static const std::vector<detail::Field<CampaignSection>> fields = {
      field(&CampaignSection::base, "base",
            {.doc = "the base study config, a path relative to the campaign file",
             .need = detail::Need::required}),
      field(&CampaignSection::name, "name",
            {.doc = "the campaign's name (a non-empty string)", .default_doc = "the file's stem"}),
      field(&CampaignSection::seeds, "seeds",
            {.doc = "every case of the product once per seed (study.seed)",
             .default_doc = "the base's seed"}),
      field(&CampaignSection::description, "description", {.doc = "what the campaign is for"}),
  };
  static const detail::Sections<CampaignFile> s = {
      detail::section("campaign", &CampaignFile::campaign, fields)};
  return s;
}
constexpr const char *kHTilde = "study.h_tilde_over_D";
constexpr const char *kBoxD = "study.box_D";

// A leaf of a varied or case table, with its dotted key.
struct Leaf {
  std::string key;
  const toml::node *node;
};

// The leaves of `t` ("section.key" for nested tables), in key order.
void flatten(const toml::table &t, const std::string &prefix, std::vector<Leaf> &out) {
  for (const auto &[k, v] : t) {
    std::string key = prefix;
    if (!key.empty()) key += '.';
    key += k.str();
    if (const toml::table *sub = v.as_table())
      flatten(*sub, key, out);
    else
      out.push_back({key, &v});
  }
}

// A node as TOML value text (what an override takes).
std::string value_text(const toml::node &n) {
  if (const auto *s = n.as_string()) return format_string(s->get());
  if (const auto *i = n.as_integer()) return std::to_string(i->get());
  if (const auto *f = n.as_floating_point()) return format_double(f->get());
  if (const auto *b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto *a = n.as_array()) {
    std::string s = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      if (k) s += ", ";
      s += value_text((*a)[k]);
    }
    return s + "]";
  }
  throw InputError(fmt::format("unsupported value {}", detail::describe(n)));
}

// A value as cases.csv and the index show it: strings bare, the rest as TOML.
std::string display_text(const toml::node &n) {
  if (const auto *s = n.as_string()) return s->get();
  return value_text(n);
}

// A value for a case name: strings bare, numbers short, arrays joined with 'x'.
std::string name_text(const toml::node &n) {
  if (const auto *s = n.as_string()) return s->get();
  if (const auto *i = n.as_integer()) return std::to_string(i->get());
  if (const auto *f = n.as_floating_point()) return fmt::format("{:.4g}", f->get());
  if (const auto *a = n.as_array()) {
    std::string s;
    for (std::size_t k = 0; k < a->size(); ++k) {
      if (k) s += 'x';
      s += name_text((*a)[k]);
    }
    return s;
  }
  return value_text(n);
}

std::string sanitize(std::string s) {
  for (char &c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_')) c = '_';
  return s;
}

std::string short_key(const std::string &key) { return key.substr(key.rfind('.') + 1); }

double number_of(const toml::node &n, const std::string &what) {
  if (const auto *i = n.as_integer()) return double(i->get());
  if (const auto *f = n.as_floating_point()) return f->get();
  throw InputError(fmt::format("'{}' must be a number, got {}", what, detail::describe(n)));
}

// The campaign's own keys of a case, turned into study overrides for its (provisional) config.
std::vector<std::string> derived_overrides(const StudyShape &shape, const std::vector<Leaf> &leaves,
                                           const std::string &where) {
  std::vector<std::string> out;
  const double D_over_d = shape.D_over_d;
  for (const Leaf &l : leaves) {
    if (l.key == kHTilde) {
      const double h_tilde = number_of(*l.node, where + kHTilde);
      if (!(h_tilde > 0))
        throw InputError(fmt::format("'{}{}' must be > 0, got {}", where, kHTilde, h_tilde));
      // h~ = h + (pi d / 6) rho*_g / (phi rho_g): the lid ratio for the lid's part.
      const double per_ratio_D = std::numbers::pi / 6.0 / kCampaignPhi / D_over_d;
      switch (shape.mode) {
      case StudyMode::free_surface:
        out.push_back("study.depth_over_D=" + format_double(h_tilde));
        break;
      case StudyMode::lid: {
        const double lid = h_tilde - shape.depth_over_D;
        if (!(lid > 0))
          throw InputError(fmt::format("'{}{}' = {} is not above the bed's own depth h/D = {} "
                                       "(lid mode: h~ = h + the lid's part)",
                                       where, kHTilde, h_tilde, shape.depth_over_D));
        out.push_back("study.lid_density_ratio=" + format_double(lid / per_ratio_D));
        break;
      }
      case StudyMode::lid_no_gravity:
        out.push_back("study.lid_density_ratio=" + format_double(h_tilde / per_ratio_D));
        break;
      }
    } else if (l.key == kBoxD) {
      const toml::array *a = l.node->as_array();
      if (a == nullptr || a->size() != 3)
        throw InputError(fmt::format("'{}{}' must be an array of 3 numbers [Lx, Ly, Lz] in D, got {}",
                                     where, kBoxD, detail::describe(*l.node)));
      std::array<double, 3> box{};
      for (std::size_t k = 0; k < 3; ++k)
        box[k] = std::round(number_of((*a)[k], where + kBoxD) * D_over_d);
      out.push_back("study.box_d=" + detail::format_array(box));
    }
  }
  return out;
}

bool is_derived(const std::string &key) { return key == kHTilde || key == kBoxD; }

struct Spec {
  std::string name;  // explicit name, or empty
  std::vector<Leaf> leaves;
};

// One case: the base with its overrides, the derived keys resolved against the case's mode.
CampaignCase make_case(const std::string &base_text, const fs::path &base_dir, const Spec &spec,
                       const std::string &where) {
  CampaignCase c;
  std::vector<std::string> plain;
  for (const Leaf &l : spec.leaves) {
    c.values.emplace_back(l.key, display_text(*l.node));
    if (!is_derived(l.key)) plain.push_back(l.key + "=" + value_text(*l.node));
  }
  try {
    // The derived keys need the case's mode and sizes, read before the checks.
    const StudyShape shape = read_study_shape(base_text, plain);
    c.overrides = plain;
    for (std::string &ov : derived_overrides(shape, spec.leaves, ""))
      c.overrides.push_back(std::move(ov));
    c.config = parse_study_config(base_text, base_dir, c.overrides);
  } catch (const InputError &e) {
    throw InputError(fmt::format("{}: {}", where, e.what()));
  }
  c.h_tilde_over_D = nominal_h_tilde_over_D(c.config);
  for (const Leaf &l : spec.leaves)
    if (l.key == kHTilde) c.h_tilde_over_D = number_of(*l.node, kHTilde);
  return c;
}

// mode-D<D/d>-h<h~/D>-s<seed>; with `full`, then every other varied key as <key><value>.
std::string case_name(const CampaignCase &c, const std::vector<Leaf> &leaves, bool full) {
  const StudySection &s = c.config.study;
  std::string name = fmt::format("{}-Dd{:.4g}-h{:.3g}-s{}", mode_name(s.mode), s.D_over_d,
                                 c.h_tilde_over_D, s.seed);
  if (!full) return sanitize(name);
  for (const Leaf &l : leaves)
    if (l.key != "study.mode" && l.key != "study.D_over_d" && l.key != kHTilde &&
        l.key != "study.seed")
      name += fmt::format("-{}{}", short_key(l.key), name_text(*l.node));
  return sanitize(name);
}

// The [campaign] section, read and checked by its table; the file's other sections are [vary]
// and [[case]].
CampaignSection campaign_section(const toml::table &root, const fs::path &base_dir,
                                 const std::string &source) {
  for (const auto &[k, v] : root) {
    const std::string_view name = k.str();
    if (std::find(std::begin(kSections), std::end(kSections), name) == std::end(kSections)) {
      const std::string_view near = detail::nearest_name(name, kSections);
      throw InputError(fmt::format("{}: unknown section [{}]{}", source, name,
                                   near.empty() ? "" : fmt::format(" (did you mean [{}]?)", near)));
    }
  }
  if (root.get_as<toml::table>("campaign") == nullptr)
    throw InputError(fmt::format("{}: missing section [campaign]", source));
  CampaignFile file;
  try {
    toml::table only;
    only.insert("campaign", *root.get_as<toml::table>("campaign"));
    detail::check_known_keys(only, detail::schema_of(sections()));
    detail::read_sections(root, base_dir, sections(), file);
    detail::require(!root["campaign"]["name"] || !file.campaign.name.empty(),
                    "'campaign.name' must be a non-empty string");
  } catch (const InputError &e) {
    throw InputError(fmt::format("{}: {}", source, e.what()));
  }
  return file.campaign;
}

// The product of one [vary] table's lists (and the seeds), as specs in key order; `label` names
// the table in messages ("vary", or "vary[2]" for the second [[vary]] table).
std::vector<Spec> one_product(const toml::table *vary, const toml::array *seeds,
                              const std::string &label, const std::string &source,
                              std::vector<std::string> &keys) {
  std::vector<std::pair<std::string, std::vector<const toml::node *>>> axes;
  if (vary) {
    std::vector<Leaf> leaves;
    flatten(*vary, "", leaves);
    for (const Leaf &l : leaves) {
      const toml::array *a = l.node->as_array();
      if (a == nullptr)
        throw InputError(fmt::format("{}: '{}.{}' must be a list of values, got {}", source, label,
                                     l.key, detail::describe(*l.node)));
      if (a->empty())
        throw InputError(fmt::format("{}: '{}.{}' is an empty list: the product has no cases",
                                     source, label, l.key));
      std::vector<const toml::node *> values;
      for (const toml::node &n : *a) values.push_back(&n);
      axes.emplace_back(l.key, std::move(values));
    }
  }
  if (seeds) {
    if (std::any_of(axes.begin(), axes.end(), [](const auto &ax) { return ax.first == "study.seed"; }))
      throw InputError(fmt::format("{}: give the seeds once: 'campaign.seeds' or '{}.study.seed'",
                                   source, label));
    std::vector<const toml::node *> values;
    for (const toml::node &n : *seeds) values.push_back(&n);
    axes.emplace_back("study.seed", std::move(values));
  }
  for (const auto &ax : axes)
    if (std::find(keys.begin(), keys.end(), ax.first) == keys.end()) keys.push_back(ax.first);
  std::vector<Spec> specs;
  if (axes.empty()) return specs;
  std::vector<std::size_t> at(axes.size(), 0);
  while (true) {
    Spec spec;
    for (std::size_t k = 0; k < axes.size(); ++k)
      spec.leaves.push_back({axes[k].first, axes[k].second[at[k]]});
    specs.push_back(std::move(spec));
    std::size_t k = axes.size();
    while (k > 0 && ++at[k - 1] == axes[k - 1].second.size()) at[--k] = 0;
    if (k == 0) break;
  }
  return specs;
}

// The products: one [vary] table, or one per [[vary]] table, one after the other; the seeds
// alone when there is none.
std::vector<Spec> product_specs(const toml::table &root, const toml::array *seeds,
                                const std::string &source, std::vector<std::string> &keys) {
  const toml::node *v = root.get("vary");
  if (v == nullptr) return one_product(nullptr, seeds, "vary", source, keys);
  if (const toml::table *t = v->as_table()) return one_product(t, seeds, "vary", source, keys);
  const toml::array *a = v->as_array();
  if (a == nullptr || a->empty() || !a->is_array_of_tables())
    throw InputError(fmt::format("{}: 'vary' must be a table ([vary]) or tables ([[vary]])",
                                 source));
  std::vector<Spec> specs;
  for (std::size_t k = 0; k < a->size(); ++k)
    for (Spec &s : one_product((*a)[k].as_table(), seeds, fmt::format("vary[{}]", k + 1), source,
                               keys))
      specs.push_back(std::move(s));
  return specs;
}

// The [[case]] tables.
std::vector<Spec> explicit_specs(const toml::table &root, const std::string &source,
                                 std::vector<std::string> &keys) {
  std::vector<Spec> specs;
  const toml::node *c = root.get("case");
  if (c == nullptr) return specs;
  const toml::array *a = c->as_array();
  if (a == nullptr || !a->is_array_of_tables())
    throw InputError(fmt::format("{}: 'case' must be an array of tables ([[case]])", source));
  for (std::size_t k = 0; k < a->size(); ++k) {
    Spec spec;
    std::vector<Leaf> leaves;
    flatten(*(*a)[k].as_table(), "", leaves);
    for (const Leaf &l : leaves) {
      if (l.key == "name") {
        const auto *s = l.node->as_string();
        if (s == nullptr || s->get().empty() || sanitize(s->get()) != s->get())
          throw InputError(fmt::format("{}: case {}: 'name' must be a non-empty string of "
                                       "letters, digits, '.', '-' and '_', got {}",
                                       source, k + 1, detail::describe(*l.node)));
        spec.name = s->get();
        continue;
      }
      if (std::find(keys.begin(), keys.end(), l.key) == keys.end()) keys.push_back(l.key);
      spec.leaves.push_back(l);
    }
    specs.push_back(std::move(spec));
  }
  return specs;
}

} // namespace

double nominal_h_tilde_over_D(const StudyConfig &cfg) {
  const StudySection &s = cfg.study;
  const double lid = std::numbers::pi / 6.0 * s.lid_density_ratio / kCampaignPhi / s.D_over_d;
  switch (s.mode) {
  case StudyMode::free_surface: return s.depth_over_D;
  case StudyMode::lid: return s.depth_over_D + lid;
  case StudyMode::lid_no_gravity: return lid;
  }
  return s.depth_over_D;
}

CampaignConfig parse_campaign(const std::string &toml_text, const fs::path &base_dir,
                              const std::string &source) {
  const toml::table root = detail::parse_toml(toml_text, source);
  const CampaignSection camp = campaign_section(root, base_dir, source);
  CampaignConfig cc;
  cc.base = camp.base;
  cc.name = camp.name.empty() ? fs::path(source).stem().string() : camp.name;
  const std::string base_text = detail::read_config_text(cc.base);
  if (!is_study_config(cc.base))
    throw InputError(fmt::format("{}: 'campaign.base' = '{}' is not a study config (no [study] "
                                 "section)",
                                 source, cc.base.string()));
  const fs::path study_dir = fs::absolute(cc.base).parent_path();

  toml::array seeds;
  for (const std::int64_t seed : camp.seeds) seeds.push_back(seed);
  std::vector<Spec> specs =
      product_specs(root, camp.seeds.empty() ? nullptr : &seeds, source, cc.varied_keys);
  const std::size_t from_product = specs.size();
  for (Spec &s : explicit_specs(root, source, cc.varied_keys)) specs.push_back(std::move(s));
  if (specs.empty())
    throw InputError(fmt::format("{}: no cases: give [vary] lists, campaign.seeds or [[case]] "
                                 "tables",
                                 source));
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const std::string where =
        k < from_product ? fmt::format("{}: case {} of the product", source, k + 1)
                         : fmt::format("{}: [[case]] {}", source, k - from_product + 1);
    CampaignCase c = make_case(base_text, study_dir, specs[k], where);
    c.config.source = cc.base;
    cc.cases.push_back(std::move(c));
  }
  // Names: mode, D/d, h~/D and seed, with the other varied keys only where those collide.
  std::map<std::string, int> short_count;
  for (std::size_t k = 0; k < specs.size(); ++k)
    ++short_count[specs[k].name.empty() ? case_name(cc.cases[k], specs[k].leaves, false)
                                        : specs[k].name];
  std::map<std::string, std::size_t> seen;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    CampaignCase &c = cc.cases[k];
    const std::string brief = case_name(c, specs[k].leaves, false);
    c.name = !specs[k].name.empty()       ? specs[k].name
             : short_count[brief] == 1 ? brief
                                       : case_name(c, specs[k].leaves, true);
    if (const auto [it, fresh] = seen.emplace(c.name, k); !fresh)
      throw InputError(fmt::format("{}: two cases are named '{}' (cases {} and {}); give the "
                                   "[[case]] a 'name' or vary what tells them apart",
                                   source, c.name, it->second + 1, k + 1));
  }
  return cc;
}

std::vector<ConfigKey> campaign_config_keys() { return detail::keys_of(sections()); }

CampaignConfig load_campaign(const fs::path &file) {
  const std::string text = detail::read_config_text(file);
  CampaignConfig cc = parse_campaign(text, fs::absolute(file).parent_path(), file.string());
  cc.source = fs::absolute(file).lexically_normal();
  return cc;
}

} // namespace granlift
