#pragma once
// `granlift campaign`: a campaign's cases (io/campaign_config.hpp) as ordinary study run folders
// DIR/cases/NAME/ (config.toml, then everything `granlift run` writes), run by a local pool of
// `granlift run` processes, with the index of campaign/index.hpp.
#include <filesystem>

#include "granlift/campaign/index.hpp"
#include "granlift/io/campaign_config.hpp"

namespace granlift::campaign {

struct CampaignOptions {
  std::filesystem::path binary; // the granlift executable that runs the cases
  int jobs = 0;                 // cases at once (0: fill the cores)
  int threads = 0;              // threads per case (0: the cores over the jobs)
  bool resume = false, overwrite = false;
  bool echo = true;             // progress lines on stderr
  double progress_every_s = 10; // seconds between progress lines
};

// The jobs x threads layout: the given values, or the cores filled (one thread per case when
// there are more cases than cores).
struct Layout {
  int jobs = 1, threads = 1;
};
Layout choose_layout(int cases, int cores, int jobs, int threads);
int available_cores();

// DIR/cases/NAME/config.toml for every case, and the index (all pending). A folder holding a
// campaign is refused (InputError) unless `overwrite` (which removes DIR/cases and the index)
// or `resume`, where the campaign must give the cases of the index, each with the config it
// wrote (the first differing case is named). Returns the index, with the statuses found in
// the case folders when resuming: done (summary.json), interrupted (checkpoint.h5), pending.
CampaignIndex prepare_campaign_folder(const CampaignConfig &cc, const std::filesystem::path &dir,
                                      bool resume, bool overwrite);

// What a case's folder says of it: done (summary.json), interrupted (checkpoint.h5), failed
// (an exit_status file of a SLURM task, non-zero; the console's last line), else pending (a
// case already failed stays failed).
void read_case_folder(const std::filesystem::path &dir, CaseRecord &c);

// Runs the cases not done yet, `jobs` at once, each `granlift run config.toml --out its folder
// --threads T`, resumed from its checkpoint when it has one. A failed case does not stop the
// others. SIGINT/SIGTERM stop every case at its next check (each writes its checkpoint) and
// throw Interrupted. Returns 0 when every case is done, 1 otherwise. Holds DIR/.campaign.lock.
int run_campaign(const CampaignConfig &cc, const std::filesystem::path &dir,
                 const CampaignOptions &opt);

// The cases with their grains, particle-steps and time here at the layout's threads (measured
// on the bench bed), and the campaign's total at the layout; nothing is written.
void print_dry_run(const CampaignConfig &cc, const CampaignOptions &opt);

} // namespace granlift::campaign
