#pragma once
// `granlift campaign CAMPAIGN.toml --out DIR --emit slurm`: the case folders and the index as
// for a local campaign, and the SLURM scripts that run them on a cluster, every path relative
// to DIR so that the folder can be copied there:
//   slurm/array.sbatch    one array task per case (cpus-per-task threads), each running its
//                         case with --resume when it has a checkpoint; the time-limit warning
//                         (--signal=B:USR1@S) makes the case checkpoint and the task requeue
//                         itself, so a long case continues over several allocations; a
//                         requeued or cancelled task stops at a checkpoint (SIGTERM) and a
//                         requeued one resumes from it; its exit status goes to the case folder
//   slurm/collect.sbatch  after the array (afterany): `granlift campaign collect DIR` rebuilds
//                         the index from the case folders, then `granlift report DIR`
//   slurm/submit.sh       sbatch of both, from DIR, with the dependency
// The binary is $GRANLIFT when set in the job's environment, else the one given (default
// `granlift`, found on PATH).
#include <filesystem>
#include <string>

#include "granlift/campaign/index.hpp"
#include "granlift/io/campaign_config.hpp"

namespace granlift::campaign {

struct SlurmOptions {
  std::string partition, account, time = "24:00:00", mem;
  int cpus_per_task = 1;
  int ntasks = 1;            // MPI ranks of each case (started with srun when more than one)
  int throttle = 0;          // at most this many array tasks at once (0: no limit)
  int warn_seconds = 300;    // the time-limit warning comes this long before the limit
  std::string binary = "granlift";
};

// Throws InputError for a bad option (named) or a folder that cannot be written.
void emit_slurm(const CampaignConfig &cc, const std::filesystem::path &dir,
                const SlurmOptions &opt, bool resume, bool overwrite);

// The index rebuilt from the case folders (summary.json: done; checkpoint.h5: interrupted;
// exit_status written by an array task: failed with its console's last line), and written.
CampaignIndex collect_index(const std::filesystem::path &dir);

} // namespace granlift::campaign
