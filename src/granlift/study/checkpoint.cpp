#include "granlift/study/checkpoint.hpp"

#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granlift/io/archive.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/record_archive.hpp"
#include "granlift/io/state_archive.hpp"
#include "granlift/on_parts.hpp"

namespace granlift {
// What the blow-up checks have seen (run_control.hpp), field by field.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(HealthRecord, peak_overlap, peak_step, peak_contact, max_speed,
                                   max_speed_step, warned_overlap)
} // namespace granlift

namespace granlift::study {

using nlohmann::json;

// The loop states and the bed measure, field by field (names as in protocol.hpp). Doubles go
// through JSON exactly: nlohmann writes the shortest text that reads back to the same double.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PourState, pass, in_pass, phi_est, steps, fall_steps, below,
                                   inserted, wanted, z_lo, z_hi, surface_before)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SettleState, steps, recent)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(BedMeasure, surface, phi_bulk, rho_bulk, h, lid_load, h_tilde,
                                   P0, inertial_number, bulk, bottom, lid)

namespace {

// The config as far as it decides the results: checkpoint and check intervals, plotting and
// where the config was read from may differ between the sessions of one run.
std::string results_toml(const StudyConfig &cfg) {
  StudyConfig c = cfg;
  c.checkpoint = CheckpointSection{};
  c.checks = ChecksSection{};
  c.output.plots = true;
  c.source.clear();
  return to_toml(c);
}

// Whether `stored` (results_toml of the run that wrote a checkpoint, by this granlift or an
// earlier one) gives `now`: the same text, or the same config as this version reads it (keys
// added since take their defaults).
bool same_results_config(const std::string &stored, const std::string &now) {
  if (stored == now) return true;
  const std::optional<StudyConfig> read = reread_study_config(stored);
  return read && results_toml(*read) == now;
}

// An enum stored as its integer, checked to lie in [0, last].
template <class E> E enum_from_json(const json &j, E last, const char *what) {
  const int v = j.get<int>();
  if (v < 0 || v > int(last))
    throw std::runtime_error(
        fmt::format("the run's {} {} is not one this granlift knows", what, v));
  return E(v);
}

std::string first_difference(const std::string &a, const std::string &b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  while (true) {
    const bool ga = bool(std::getline(sa, la)), gb = bool(std::getline(sb, lb));
    if (!ga && !gb)
      return "";
    if (!ga)
      la = "(nothing)";
    if (!gb)
      lb = "(nothing)";
    if (la != lb || !ga || !gb)
      return fmt::format("checkpoint has '{}', this config '{}'", la, lb);
  }
}

// The run's phase and the protocol's loop states (the force rows go to the archive).
json run_json(const RunState &run) {
  return {
      {"phase", int(run.phase)},
      {"prepare",
       {{"stage", int(run.prepare.stage)},
        {"pour", run.prepare.pour},
        {"settle", run.prepare.settle}}},
      {"settle_no_gravity", run.settle_no_gravity},
      {"settled", run.settled},
      {"measure", run.measure},
      {"n_drive", run.n_drive},
      {"step0", run.step0},
      {"k", run.k},
      {"particle_steps_drive0", run.particle_steps_drive0},
      {"wall_before", run.wall_before},
      {"drive_wall_before", run.drive_wall_before},
      {"health", run.health},
  };
}

void read_run(const json &j, RunState &r) {
  r.phase = enum_from_json(j.at("phase"), RunPhase::results, "phase");
  r.prepare.stage = enum_from_json(j.at("prepare").at("stage"), PrepareStage::done, "stage");
  r.prepare.pour = j.at("prepare").at("pour").get<PourState>();
  r.prepare.settle = j.at("prepare").at("settle").get<SettleState>();
  r.settle_no_gravity = j.at("settle_no_gravity").get<SettleState>();
  r.settled = j.at("settled");
  r.measure = j.at("measure").get<BedMeasure>();
  r.n_drive = j.at("n_drive"), r.step0 = j.at("step0"), r.k = j.at("k");
  r.particle_steps_drive0 = j.at("particle_steps_drive0");
  r.wall_before = j.at("wall_before"), r.drive_wall_before = j.at("drive_wall_before");
  // Checkpoints written before the health record: its findings start afresh.
  if (j.contains("health")) r.health = j.at("health").get<HealthRecord>();
}

// The bed besides its engine state: which ids are which, the RNG, the series so far.
json bed_json(const Bed &bed) {
  std::ostringstream rng;
  rng << bed.rng;
  const PackingInfo &info = bed.info;
  return {{"bottom", {info.bottom_begin, info.bottom_end}},
          {"lid", {info.lid_begin, info.lid_end}},
          {"next_id", info.next_id},
          {"has_cylinder", info.has_cylinder},
          {"rng", rng.str()},
          {"series_every", bed.series_every},
          {"particle_steps", bed.particle_steps},
          {"settled", bed.settled},
          {"exact_packing", bed.exact_packing}};
}

Bed read_bed(const json &b, const Archive &a, const StudyConfig &cfg, const StudyGeometry &geo,
             Domain *domain) {
  PackingInfo info;
  info.bottom_begin = b.at("bottom").at(0), info.bottom_end = b.at("bottom").at(1);
  info.lid_begin = b.at("lid").at(0), info.lid_end = b.at("lid").at(1);
  info.next_id = b.at("next_id"), info.has_cylinder = b.at("has_cylinder");
  Bed bed(Simulation(study_setup(cfg, geo), get_state(a, "sim."), domain), info, 0);
  std::istringstream rng(b.at("rng").get<std::string>());
  rng >> bed.rng;
  if (rng.fail())
    throw std::runtime_error("the random-number state is malformed");
  bed.series_every = b.at("series_every");
  bed.particle_steps = b.at("particle_steps");
  bed.settled = b.at("settled");
  bed.exact_packing = b.at("exact_packing");
  bed.series = a.text("series");
  return bed;
}

// The angular-stress and field sums, when the run has them.
void read_measurements(const json &j, const Archive &a, Checkpoint &c) {
  if (j.contains("angular")) {
    AngularStress::Sums s;
    s.samples = j.at("angular_samples");
    s.length = j.at("angular").at("length"), s.diameter = j.at("angular").at("diameter");
    s.fx = a.doubles("angular.fx"), s.fy = a.doubles("angular.fy");
    s.fz = a.doubles("angular.fz");
    c.angular = std::move(s);
  }
  if (a.has("fields.sums")) {
    c.field_sums = a.doubles("fields.sums");
    c.field_samples = j.at("fields_samples");
  }
}

} // namespace

void write_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                      const RunState &run, const Bed &bed, const AngularStress *angular,
                      const FieldGrid *fields) {
  Archive a;
  a.put_text("config", results_toml(cfg));
  json j = run_json(run);
  j["bed"] = bed_json(bed);
  j["angular_samples"] = angular ? angular->samples() : 0;
  j["fields_samples"] = fields ? fields->samples() : 0;
  if (angular) {
    const AngularStress::Sums s = angular->sums();
    j["angular"] = {{"length", s.length}, {"diameter", s.diameter}};
    a.put("angular.fx", s.fx), a.put("angular.fy", s.fy), a.put("angular.fz", s.fz);
  }
  if (fields)
    a.put("fields.sums", fields->sums());
  a.put_text("run", j.dump());
  a.put_text("series", bed.series);
  put_fields(a, "rows.", run.rows);
  put_state(a, "sim.", bed.sim.state());  // collective on a part
  lead_writes(bed.sim.domain(), [&] { a.write(file, kCheckpointFormat, kCheckpointVersion); });
}

Checkpoint read_checkpoint(const std::filesystem::path &file, const StudyConfig &cfg,
                           const StudyGeometry &geo, Domain *domain) {
  const auto bad = [&](const std::string &what) {
    return InputError(fmt::format("cannot resume from {}: {}", file.string(), what));
  };
  Archive a;
  try {
    a = Archive::read(file, kCheckpointFormat, kCheckpointVersion);
  } catch (const std::exception &e) {
    throw bad(e.what());
  }
  const std::string stored = a.text("config"), now = results_toml(cfg);
  if (!same_results_config(stored, now))
    throw bad("it was written for another config (" + first_difference(stored, now) +
              "); resume with the config of the run, or start a new run in another folder");
  Checkpoint c;
  try {
    const json j = json::parse(a.text("run"));
    read_run(j, c.run);
    get_fields(a, "rows.", c.run.rows, "force row");
    c.bed.emplace(read_bed(j.at("bed"), a, cfg, geo, domain));
    read_measurements(j, a, c);
  } catch (const InputError &) {
    throw;
  } catch (const std::exception &e) {
    throw bad(e.what());
  }
  return c;
}

} // namespace granlift::study
