#include "granlift/campaign/index.hpp"

#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"

namespace granlift::campaign {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr CaseStatus kStatuses[] = {CaseStatus::pending, CaseStatus::running, CaseStatus::done,
                                    CaseStatus::failed, CaseStatus::interrupted};

CaseStatus parse_status(const std::string &s) {
  for (CaseStatus c : kStatuses)
    if (s == status_name(c)) return c;
  throw std::runtime_error("unknown case status '" + s + "'");
}

std::string csv_field(std::string s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number_text(const json &v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_number()) return v.dump();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) return v.get<std::string>();
  return "";
}

std::string cases_csv(const CampaignIndex &index) {
  std::string s = "name";
  const auto add = [&s](const std::string &field) {
    s += ',';
    s += field;
  };
  for (const std::string &k : index.varied_keys) add(csv_field(k));
  add("status,exit_status,particles_estimate,particle_steps_estimate");
  for (const std::string &c : summary_columns()) add(c);
  s += '\n';
  for (const CaseRecord &c : index.cases) {
    s += csv_field(c.name);
    std::map<std::string, std::string> values(c.values.begin(), c.values.end());
    for (const std::string &k : index.varied_keys) add(csv_field(values[k]));
    add(fmt::format("{},{},{:.0f},{:.4g}", status_name(c.status),
                    c.exit_status >= 0 ? std::to_string(c.exit_status) : std::string(),
                    c.estimate.particles, c.estimate.particle_steps()));
    for (const std::string &col : summary_columns())
      add(c.summary.is_object() && c.summary.contains(col) ? number_text(c.summary[col])
                                                           : std::string());
    s += '\n';
  }
  return s;
}

} // namespace

const char *status_name(CaseStatus s) {
  switch (s) {
  case CaseStatus::pending: return "pending";
  case CaseStatus::running: return "running";
  case CaseStatus::done: return "done";
  case CaseStatus::failed: return "failed";
  case CaseStatus::interrupted: return "interrupted";
  }
  return "pending";
}

const std::vector<std::string> &summary_columns() {
  static const std::vector<std::string> c = {
      "mode",          "D_over_d",         "h_tilde_over_D",        "h_over_D",
      "phi_bulk",      "P0_Pa",            "inertial_number",       "Cd",
      "Cd_sem",        "lift_over_buoyancy", "lift_over_buoyancy_sem", "sigma_n_front_over_P0",
      "sigma_n_rear_over_P0", "eq4_lift_over_buoyancy", "particles", "steps",
      "wall_s",        "particle_steps_per_s", "peak_overlap_d"};
  return c;
}

void write_index(const fs::path &dir, const CampaignIndex &index) {
  json cases = json::array();
  for (const CaseRecord &c : index.cases) {
    json values = json::object();
    for (const auto &[k, v] : c.values) values[k] = v;
    cases.push_back({{"name", c.name},
                     {"folder", c.folder()},
                     {"values", values},
                     {"status", status_name(c.status)},
                     {"exit_status", c.exit_status},
                     {"last_line", c.last_line},
                     {"estimate",
                      {{"particles", c.estimate.particles},
                       {"prepare_steps", c.estimate.prepare_steps},
                       {"drive_steps", c.estimate.drive_steps}}},
                     {"summary", c.summary}});
  }
  const json j = {{"format", kIndexFormat},       {"version", kIndexVersion},
                  {"name", index.name},           {"campaign_file", index.campaign_file},
                  {"base", index.base},           {"varied_keys", index.varied_keys},
                  {"cases", cases}};
  write_file_atomic(dir / "campaign.json", j.dump(2) + "\n");
  write_file_atomic(dir / "cases.csv", cases_csv(index));
}

CampaignIndex read_index(const fs::path &dir) {
  const fs::path file = dir / "campaign.json";
  std::ifstream f(file);
  if (!f) throw InputError(fmt::format("'{}' holds no campaign (no campaign.json)", dir.string()));
  CampaignIndex index;
  try {
    std::stringstream text;
    text << f.rdbuf();
    const json j = json::parse(text.str());
    if (j.at("format") != kIndexFormat || j.at("version") != kIndexVersion)
      throw std::runtime_error("not a granlift campaign index of version " +
                               std::to_string(kIndexVersion));
    index.name = j.at("name");
    index.campaign_file = j.at("campaign_file");
    index.base = j.at("base");
    index.varied_keys = j.at("varied_keys").get<std::vector<std::string>>();
    for (const json &c : j.at("cases")) {
      CaseRecord r;
      r.name = c.at("name");
      for (const auto &[k, v] : c.at("values").items()) r.values.emplace_back(k, v.get<std::string>());
      r.status = parse_status(c.at("status"));
      r.exit_status = c.at("exit_status");
      r.last_line = c.at("last_line");
      r.estimate.particles = c.at("estimate").at("particles");
      r.estimate.prepare_steps = c.at("estimate").at("prepare_steps");
      r.estimate.drive_steps = c.at("estimate").at("drive_steps");
      r.summary = c.at("summary");
      index.cases.push_back(std::move(r));
    }
  } catch (const std::exception &e) {
    throw InputError(fmt::format("cannot read '{}': {}", file.string(), e.what()));
  }
  return index;
}

std::string status_table(const CampaignIndex &index) {
  std::string s = fmt::format("campaign {} ({} cases; base {})\n", index.name,
                              index.cases.size(), index.base);
  s += fmt::format("{:<44} {:<11} {:>4} {:>8} {:>7} {:>9} {:>8} {:>9}\n", "case", "status",
                   "exit", "h~/D", "Cd", "lift/buoy", "sn(0)/P0", "particles");
  std::map<CaseStatus, int> count;
  for (const CaseRecord &c : index.cases) {
    ++count[c.status];
    const json &m = c.summary;
    const auto num = [&](const char *k, const char *f) -> std::string {
      return m.is_object() && m.contains(k) && m[k].is_number()
                 ? fmt::format(fmt::runtime(f), m[k].get<double>())
                 : "-";
    };
    s += fmt::format("{:<44} {:<11} {:>4} {:>8} {:>7} {:>9} {:>8} {:>9}\n", c.name,
                     status_name(c.status),
                     c.exit_status >= 0 ? std::to_string(c.exit_status) : "-",
                     num("h_tilde_over_D", "{:.3g}"), num("Cd", "{:.3g}"),
                     num("lift_over_buoyancy", "{:.3g}"), num("sigma_n_front_over_P0", "{:.3g}"),
                     m.is_object() && m.contains("particles")
                         ? m["particles"].dump()
                         : fmt::format("~{:.0f}", c.estimate.particles));
    if (c.status == CaseStatus::failed && !c.last_line.empty())
      s += fmt::format("    {}\n", c.last_line);
  }
  s += "total:";
  for (CaseStatus st : kStatuses)
    if (count[st] > 0) s += fmt::format(" {} {}", count[st], status_name(st));
  return s + "\n";
}

} // namespace granlift::campaign
