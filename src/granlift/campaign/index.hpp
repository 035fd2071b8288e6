#pragma once
// The campaign's index: DIR/campaign.json (every case with its varied values, status, exit
// status, last log line, estimate and summary.json) and DIR/cases.csv (the same, a row per
// case, the main summary numbers as columns), both rewritten atomically as cases end.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "granlift/campaign/estimate.hpp"

namespace granlift::campaign {

inline constexpr const char *kIndexFormat = "granlift-campaign";
inline constexpr int kIndexVersion = 1;

// pending: not started; running; done: exit 0 and summary.json; failed: exit 2, 3, 4 or
// another non-zero status; interrupted: stopped by a signal, resumable from its checkpoint.
enum class CaseStatus { pending, running, done, failed, interrupted };
const char *status_name(CaseStatus s);

struct CaseRecord {
  std::string name;
  std::vector<std::pair<std::string, std::string>> values; // varied key -> value (strings bare)
  CaseStatus status = CaseStatus::pending;
  int exit_status = -1;    // of its last run (-1: none)
  std::string last_line;   // of its console output, for a failure
  CaseEstimate estimate;
  nlohmann::json summary;  // its summary.json once done (null before)
  std::string folder() const { return "cases/" + name; }  // relative to DIR
};

struct CampaignIndex {
  std::string name;
  std::string campaign_file, base;       // as given (absolute paths)
  std::vector<std::string> varied_keys;  // columns of cases.csv
  std::vector<CaseRecord> cases;
};

// The summary numbers that cases.csv and `campaign status` show, in order.
const std::vector<std::string> &summary_columns();

void write_index(const std::filesystem::path &dir, const CampaignIndex &index);
// Throws InputError naming the file when DIR holds no readable campaign.json.
CampaignIndex read_index(const std::filesystem::path &dir);
// The table of `granlift campaign status`: a line per case and the totals.
std::string status_table(const CampaignIndex &index);

} // namespace granlift::campaign
