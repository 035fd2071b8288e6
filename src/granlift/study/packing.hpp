#pragma once
// A settled bed kept for reuse (study.packing_file): written by save_packing before the drive,
// read by load_packing at the start of a study.
#include <filesystem>

#include "granlift/io/study_config.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift::study {

// The packing: particle CSV plus a JSON file beside it (same name, extension .json) with the
// id ranges of the groups, the box, the material and the cylinder, and the whole engine state
// (same name, extension .h5: contact history included) from which load_packing restarts
// exactly, without settling again, when the material, dt and skin are the same.
// On the parts of a decomposed box: collective, the lead part writes.
void save_packing(const std::filesystem::path &csv, const Bed &bed, const StudyConfig &cfg,
                  const StudyGeometry &geo);
// Throws InputError naming 'study.packing_file' when a file is missing or the packing does not
// match the config (box, grain diameter and density, cylinder, lid density).
// With a `domain`, the bed is this process's part of the box (every part reads the files).
Bed load_packing(const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log,
                 Domain *domain = nullptr);

} // namespace granlift::study
