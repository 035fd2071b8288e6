#pragma once
// `granlift run STUDY.toml`: the whole lift study of physics.md §3-4 from one config, into one
// output folder:
//   config.resolved.toml  every key with its value
//   log.txt               the lines printed on stderr (derived quantities, phases, warnings)
//   packing.csv/.json     the settled bed before the drive (reusable: study.packing_file)
//   forces.csv            step,time_s,displacement_D,drag_N,lift_N,force_y_N,contacts
//                         (from the start of the drive; instantaneous values every
//                         study.sample_every steps, row 0 is the bed at rest)
//   summary.json          steady averages and the normalisations of physics.md §4
//   stress_angular.csv    Eq. A4 on the cylinder, averaged over the steady window
//   fields.h5 / .xdmf     coarse-grained fields, averaged over the steady window
//   series.csv            the engine's series (io/series.hpp) over every phase
//   final_state.csv       the state at the end
//   figures/              analysis/plot_run.py, when python3 and the script are there
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "granlift/domain.hpp"
#include "granlift/io/study_config.hpp"
#include "granlift/run_control.hpp"

namespace granlift::study {

struct StudyRunOptions {
  std::filesystem::path plot_script; // empty: no figures
  std::filesystem::path python = "/usr/bin/python3";
  bool echo = true;       // print the log on stderr as well
  bool resume = false;    // continue from out_dir/checkpoint.h5 (the same config)
  bool overwrite = false; // replace a previous run's files in out_dir
  // This process's part of a box cut over several processes (domain.hpp), or none: every part
  // runs the same study, the lead part writes the files (on_parts.hpp).
  Domain *domain = nullptr;
};

// Runs the study of `cfg` into `out_dir` (created if needed) and returns summary.json's
// content. Writes out_dir/checkpoint.h5 every checkpoint.every steps and on SIGINT/SIGTERM
// (then throws Interrupted); removes it at the end unless checkpoint.keep. Throws InputError
// if out_dir holds a previous run (without options.overwrite or options.resume), or, resuming,
// if there is no checkpoint or it was written for another config.
nlohmann::json run_study(const StudyConfig &cfg, const std::filesystem::path &out_dir,
                         const StudyRunOptions &options);

// The CLI entry: load the config (with overrides), run, return the exit status (0).
// InputError propagates to the caller (exit status 2).
int run_study_command(const std::filesystem::path &config, const std::filesystem::path &out_dir,
                      const std::vector<std::string> &overrides, const StudyRunOptions &options);

} // namespace granlift::study
