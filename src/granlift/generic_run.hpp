#pragma once
// `granlift run CONFIG.toml` without a [study] section: the particles of [particles] in the
// domain, walls and cylinder of the config, for time.steps steps. Writes into the output
// folder config.resolved.toml, log.txt, series.csv, final_state.csv, snapshots
// (output.snapshot_every) and checkpoint.h5 (every checkpoint.every steps and on SIGINT/SIGTERM; removed at the end
// unless checkpoint.keep), with the same rules as the study (run_control.hpp): --resume
// continues bitwise, --overwrite replaces a previous run, a blow-up stops the run (BlowUp).
#include <filesystem>

#include "granlift/io/config.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

SimulationSetup run_setup(const RunConfig &cfg);

struct GenericRunOptions {
  bool resume = false, overwrite = false;
  bool echo = true; // progress lines on stderr
  // This process's part of a box cut over several processes (domain.hpp), or none: every part
  // runs the same steps, the lead part writes the files (on_parts.hpp).
  Domain *domain = nullptr;
};

void run_generic(const RunConfig &cfg, const std::filesystem::path &out,
                 const GenericRunOptions &options);

} // namespace granlift
