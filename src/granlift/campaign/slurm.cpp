#include "granlift/campaign/slurm.hpp"

#include <sys/stat.h>

#include <regex>

#include <fmt/format.h>

#include "granlift/campaign/campaign.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"

namespace granlift::campaign {

namespace fs = std::filesystem;

namespace {

// A word for a bash script in single quotes.
std::string quoted(const std::string &s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void check_options(const SlurmOptions &opt) {
  if (!std::regex_match(opt.time, std::regex(R"(^(\d+-)?\d{1,3}:\d{2}:\d{2}$|^\d+$)")))
    throw InputError(fmt::format("--time must be HH:MM:SS, D-HH:MM:SS or minutes, got '{}'",
                                 opt.time));
  if (opt.cpus_per_task < 1 || opt.cpus_per_task > 1024)
    throw InputError(fmt::format("--cpus-per-task must lie in [1, 1024], got {}", opt.cpus_per_task));
  if (opt.ntasks < 1 || opt.ntasks > 4096)
    throw InputError(fmt::format("--ntasks must lie in [1, 4096], got {}", opt.ntasks));
  if (opt.throttle < 0)
    throw InputError(fmt::format("--throttle must be >= 0 (0: no limit), got {}", opt.throttle));
  if (opt.warn_seconds < 30 || opt.warn_seconds > 65535)
    throw InputError(fmt::format("--warn-seconds must lie in [30, 65535], got {}", opt.warn_seconds));
  for (const std::string *s : {&opt.partition, &opt.account, &opt.mem, &opt.binary})
    if (s->find_first_of("\n\r") != std::string::npos)
      throw InputError("SLURM options may not hold line breaks");
}

std::string array_script(const CampaignIndex &index, const SlurmOptions &opt) {
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# The campaign {}: one task per case (granlift campaign --emit slurm).\n",
                   index.name);
  s += fmt::format("#SBATCH --job-name=granlift-{}\n", index.name);
  s += fmt::format("#SBATCH --array=0-{}{}\n", index.cases.size() - 1,
                   opt.throttle > 0 ? fmt::format("%{}", opt.throttle) : "");
  s += fmt::format("#SBATCH --cpus-per-task={}\n#SBATCH --ntasks={}\n", opt.cpus_per_task,
                   opt.ntasks);
  s += fmt::format("#SBATCH --time={}\n", opt.time);
  if (!opt.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", opt.partition);
  if (!opt.account.empty()) s += fmt::format("#SBATCH --account={}\n", opt.account);
  if (!opt.mem.empty()) s += fmt::format("#SBATCH --mem={}\n", opt.mem);
  s += fmt::format("#SBATCH --signal=B:USR1@{}\n", opt.warn_seconds);
  s += "#SBATCH --requeue\n#SBATCH --open-mode=append\n#SBATCH --output=slurm/logs/%A_%a.out\n";
  s += R"(#
# Run from the campaign folder (slurm/submit.sh does). Each task runs its case with --resume
# when the case has a checkpoint. USR1, the warning before the time limit, makes the case write
# its checkpoint and stop, and the task requeue itself; SIGTERM (scancel, scontrol requeue)
# reaches the case directly, which stops at a checkpoint too. A case of several tasks runs its
# ranks with srun (the cluster's MPI plugin: MpiDefault, or SLURM_MPI_TYPE=pmix), which passes
# the signals on to every rank; the ranks stop together at one step.
set -u
cases=(
)";
  for (const CaseRecord &c : index.cases) s += "  " + quoted(c.folder()) + "\n";
  s += ")\n";
  s += fmt::format("granlift=\"${{GRANLIFT:-{}}}\"\n", opt.binary);
  s += R"(case_dir=${cases[$SLURM_ARRAY_TASK_ID]}
if [ -f "$case_dir/summary.json" ]; then
  echo "granlift: $case_dir is done"
  exit 0
fi
args=(run "$case_dir/config.toml" --out "$case_dir" --threads "${SLURM_CPUS_PER_TASK:-1}")
if [ -f "$case_dir/checkpoint.h5" ]; then
  args+=(--resume)
elif [ -f "$case_dir/config.resolved.toml" ]; then
  args+=(--overwrite)
fi
rm -f "$case_dir/exit_status"
launch=()
if [ "${SLURM_NTASKS:-1}" -gt 1 ]; then
  launch=(srun --ntasks="$SLURM_NTASKS" --cpus-per-task="${SLURM_CPUS_PER_TASK:-1}" --kill-on-bad-exit=1)
fi
requeue=0
trap 'requeue=1; kill -TERM "$pid" 2>/dev/null' USR1
trap ':' TERM
echo "granlift: task $SLURM_ARRAY_TASK_ID (job ${SLURM_ARRAY_JOB_ID}_$SLURM_ARRAY_TASK_ID, restart ${SLURM_RESTART_COUNT:-0}) runs $case_dir: ${launch[*]} ${args[*]}"
"${launch[@]}" "$granlift" "${args[@]}" >> "$case_dir/console.txt" 2>&1 &
pid=$!
while kill -0 "$pid" 2>/dev/null; do wait "$pid"; done
wait "$pid"
rc=$?
echo "$rc" > "$case_dir/exit_status"
echo "granlift: $case_dir ended with exit status $rc"
if [ "$requeue" = 1 ] && [ -f "$case_dir/checkpoint.h5" ]; then
  echo "granlift: the time limit is near; requeued to continue from the checkpoint"
  scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
  exit 0
fi
exit "$rc"
)";
  return s;
}

std::string collect_script(const CampaignIndex &index, const SlurmOptions &opt) {
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# After the array of the campaign {}: the index from the case folders, then "
                   "the report.\n",
                   index.name);
  s += fmt::format("#SBATCH --job-name=granlift-{}-collect\n#SBATCH --cpus-per-task=1\n"
                   "#SBATCH --ntasks=1\n#SBATCH --time=01:00:00\n",
                   index.name);
  if (!opt.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", opt.partition);
  if (!opt.account.empty()) s += fmt::format("#SBATCH --account={}\n", opt.account);
  s += "#SBATCH --open-mode=append\n#SBATCH --output=slurm/logs/collect_%j.out\n";
  s += fmt::format("granlift=\"${{GRANLIFT:-{}}}\"\n", opt.binary);
  s += R"("$granlift" campaign collect .
collected=$?
"$granlift" report .
reported=$?
[ "$collected" -le 1 ] && [ "$reported" -eq 0 ]
)";
  return s;
}

std::string submit_script() {
  return R"(#!/bin/bash
# Submits the campaign's array and, after it, the job that collects the index and draws the
# report. Run it from anywhere: the jobs run in this campaign folder.
set -eu
cd "$(dirname "$0")/.."
mkdir -p slurm/logs
array=$(sbatch --parsable "$@" slurm/array.sbatch)
array=${array%%;*}
collect=$(sbatch --parsable --dependency=afterany:"$array" slurm/collect.sbatch)
collect=${collect%%;*}
echo "array job $array, collect job $collect"
)";
}

void write_script(const fs::path &file, const std::string &text) {
  write_file_atomic(file, text);
  ::chmod(file.c_str(), 0755);
}

} // namespace

void emit_slurm(const CampaignConfig &cc, const fs::path &dir, const SlurmOptions &opt,
                bool resume, bool overwrite) {
  check_options(opt);
  const CampaignIndex index = prepare_campaign_folder(cc, dir, resume, overwrite);
  fs::create_directories(dir / "slurm" / "logs");
  write_script(dir / "slurm" / "array.sbatch", array_script(index, opt));
  write_script(dir / "slurm" / "collect.sbatch", collect_script(index, opt));
  write_script(dir / "slurm" / "submit.sh", submit_script());
}

CampaignIndex collect_index(const fs::path &dir) {
  CampaignIndex index = read_index(dir);
  for (CaseRecord &c : index.cases) read_case_folder(dir, c);
  write_index(dir, index);
  return index;
}

} // namespace granlift::campaign
