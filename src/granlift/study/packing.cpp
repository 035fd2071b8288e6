#include "granlift/study/packing.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granlift/io/archive.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/io/state_archive.hpp"
#include "granlift/on_parts.hpp"

namespace granlift::study {

namespace fs = std::filesystem;

namespace {

constexpr const char *kPackingStateFormat = "granlift-packing-state";
constexpr std::uint64_t kPackingStateVersion = 2; // 2: no reverse pair index

fs::path state_file_of(const fs::path &csv) {
  fs::path p = csv;
  return p.replace_extension(".h5");
}

// What the contact history depends on besides the geometry that packing.json checks.
std::vector<double> material_values(const StudyConfig &cfg) {
  const Material &m = cfg.material;
  return {m.diameter, m.density, m.young, m.poisson, m.restitution, m.friction, cfg.time.dt, cfg.neighbor.skin};
}

InputError packing_error(const fs::path &csv, const std::string &what) {
  return InputError(fmt::format("'study.packing_file' {}: {}", csv.string(), what));
}

} // namespace

void save_packing(const std::filesystem::path &csv, const Bed &bed, const StudyConfig &cfg,
                  const StudyGeometry &geo) {
  const SimulationState state = bed.sim.state();  // collective on a part
  const std::optional<Cylinder> &cyl = bed.sim.setup().cylinder;
  nlohmann::json j = {
      {"format", "granlift-packing-1"},
      {"particles_csv", csv.filename().string()},
      {"box_m", {geo.Lx, geo.Ly, geo.Lz}},
      {"grain_diameter_m", cfg.material.diameter},
      {"grain_density", cfg.material.density},
      {"polydispersity", cfg.study.polydispersity},
      {"size_std", cfg.study.size_std},
      {"size_cut", cfg.study.size_cut},
      {"seed", cfg.study.seed},
      {"bottom_ids", {bed.info.bottom_begin, bed.info.bottom_end}},
      {"lid_ids", {bed.info.lid_begin, bed.info.lid_end}},
      {"lid_density_ratio", bed.info.has_lid() ? cfg.study.lid_density_ratio : 0.0},
      {"next_id", bed.info.next_id},
      {"cylinder",
       cyl ? nlohmann::json{{"cx_m", cyl->cx}, {"cz_m", cyl->cz}, {"diameter_m", 2 * cyl->radius}}
           : nlohmann::json(nullptr)},
      {"step", bed.sim.step_count()},
      {"state_file", state_file_of(csv).filename().string()},
  };
  // The whole engine state, contact history included: a drive from it starts from exactly this
  // bed, with no settling again (load_packing).
  lead_writes(bed.sim.domain(), [&] {
    write_particle_csv(csv, state.particles);
    Archive a;
    put_state(a, "sim.", state);
    a.put("material", material_values(cfg));
    a.write(state_file_of(csv), kPackingStateFormat, kPackingStateVersion);
    fs::path meta = csv;
    meta.replace_extension(".json");
    write_file_atomic(meta, j.dump(2) + "\n");
  });
}

namespace {

nlohmann::json read_description(const fs::path &csv, const fs::path &meta_path) {
  const auto bad = [&](const std::string &what) { return packing_error(csv, what); };
  if (!fs::exists(csv))
    throw bad("file not found");
  if (!fs::exists(meta_path))
    throw bad(fmt::format("its description {} is missing (written beside packing.csv)",
                          meta_path.filename().string()));
  nlohmann::json j;
  try {
    std::ifstream in(meta_path);
    j = nlohmann::json::parse(in);
  } catch (const std::exception &e) {
    throw bad(fmt::format("cannot read {}: {}", meta_path.filename().string(), e.what()));
  }
  if (j.value("format", "") != "granlift-packing-1")
    throw bad(
        fmt::format("{} is not a granlift packing description", meta_path.filename().string()));
  return j;
}

bool same(double a, double b) {
  return std::fabs(a - b) <= 1e-9 * std::max(std::fabs(a), std::fabs(b));
}

// The packing's box, material and cylinder against the config's.
void check_description(const nlohmann::json &j, const fs::path &csv, const StudyConfig &cfg,
                       const StudyGeometry &geo) {
  const auto bad = [&](const std::string &what) { return packing_error(csv, what); };
  const auto box = j.at("box_m").get<std::vector<double>>();
  if (box.size() != 3 || !same(box[0], geo.Lx) || !same(box[1], geo.Ly) || !same(box[2], geo.Lz))
    throw bad(fmt::format("the packing's box [{:.6g}, {:.6g}, {:.6g}] m differs from "
                          "study.box_d = [{:.6g}, {:.6g}, {:.6g}] m",
                          box.at(0), box.at(1), box.at(2), geo.Lx, geo.Ly, geo.Lz));
  if (!same(j.at("grain_diameter_m").get<double>(), cfg.material.diameter))
    throw bad("its grain diameter differs from material.diameter");
  if (!same(j.at("grain_density").get<double>(), cfg.material.density))
    throw bad("its grain density differs from material.density");
  if (j.at("cylinder").is_null())
    throw bad("the packing has no cylinder");
  const auto &c = j.at("cylinder");
  if (!same(c.at("diameter_m").get<double>(), geo.D))
    throw bad(fmt::format("its cylinder diameter {:.6g} m differs from the config's {:.6g} m",
                          c.at("diameter_m").get<double>(), geo.D));
  if (!same(c.at("cx_m").get<double>(), geo.cx))
    throw bad(fmt::format("its cylinder axis at x = {:.6g} m is not at the box centre "
                          "{:.6g} m",
                          c.at("cx_m").get<double>(), geo.cx));
  if (!same(c.at("cz_m").get<double>(), geo.cz))
    throw bad(fmt::format("its cylinder axis height {:.6g} m differs from "
                          "study.axis_height_over_D x D = {:.6g} m",
                          c.at("cz_m").get<double>(), geo.cz));
}

// The id ranges of the groups, and the lid against the config's mode and lid density.
PackingInfo packing_info(const nlohmann::json &j, const fs::path &csv, const StudyConfig &cfg) {
  PackingInfo info;
  const auto bottom = j.at("bottom_ids").get<std::vector<std::int64_t>>();
  const auto lid = j.at("lid_ids").get<std::vector<std::int64_t>>();
  info.bottom_begin = bottom.at(0), info.bottom_end = bottom.at(1);
  info.lid_begin = lid.at(0), info.lid_end = lid.at(1);
  info.next_id = j.at("next_id").get<std::int64_t>();
  info.has_cylinder = true;
  if (info.has_lid()) {
    if (!has_lid(cfg.study.mode))
      throw packing_error(csv, "the packing has a lid, and study.mode = \"free_surface\" has none");
    if (!same(j.at("lid_density_ratio").get<double>(), cfg.study.lid_density_ratio))
      throw packing_error(
          csv, fmt::format("its lid density ratio {} differs from study.lid_density_ratio = {}",
                           j.at("lid_density_ratio").get<double>(), cfg.study.lid_density_ratio));
  }
  return info;
}

// The exact state (packing.h5), when it is there and was made with this material and dt.
std::optional<Bed> restore_exact(const fs::path &csv, const PackingInfo &info,
                                 const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log,
                                 Domain *domain) {
  const fs::path state_file = state_file_of(csv);
  if (!fs::exists(state_file))
    return std::nullopt;
  try {
    const Archive a = Archive::read(state_file, kPackingStateFormat, kPackingStateVersion);
    if (a.doubles("material") == material_values(cfg)) {
      Simulation sim(study_setup(cfg, geo), get_state(a, "sim."), domain);
      Bed bed(std::move(sim), info, cfg.study.seed ^ 0x9e3779b97f4a7c15ULL);
      bed.exact_packing = true;
      bed.start_series(cfg.output.series_every);
      log.print("packing: {} grains restored exactly (contact history included) from {}",
                bed.sim.box_grain_count(), state_file.string());
      return bed;
    }
    log.print("packing: {} was made with another material, dt or skin: starting from the "
              "particle file",
              state_file.filename().string());
  } catch (const std::exception &e) {
    log.warn(fmt::format("packing: cannot use {} ({}); starting from the particle file",
                         state_file.string(), e.what()));
  }
  return std::nullopt;
}

// The bed from the particle file, its groups from the id ranges, the cylinder added.
Bed bed_from_particles(const fs::path &csv, const PackingInfo &info, const StudyConfig &cfg,
                       const StudyGeometry &geo, StudyLog &log, Domain *domain) {
  Particles p = read_particle_csv(csv);
  check_particles_in_box(p, geo.box);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::int64_t id = p.id[i];
    if (id >= info.bottom_begin && id < info.bottom_end)
      p.group[i] = kBottom;
    else if (id >= info.lid_begin && id < info.lid_end)
      p.group[i] = kLid;
    else
      p.group[i] = kBulk;
  }
  Simulation sim = make_study_simulation(cfg, geo, std::move(p), domain);
  sim.set_cylinder(geo.cylinder());
  Bed bed(std::move(sim), info, cfg.study.seed ^ 0x9e3779b97f4a7c15ULL);
  bed.start_series(cfg.output.series_every);
  log.print("packing: {} grains read from {}", bed.sim.box_grain_count(), csv.string());
  return bed;
}

} // namespace

Bed load_packing(const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log,
                 Domain *domain) {
  const fs::path csv = cfg.study.packing_file;
  fs::path meta_path = csv;
  meta_path.replace_extension(".json");
  const nlohmann::json j = read_description(csv, meta_path);
  PackingInfo info;
  try {
    check_description(j, csv, cfg, geo);
    info = packing_info(j, csv, cfg);
  } catch (const nlohmann::json::exception &e) {
    throw packing_error(csv,
                        fmt::format("malformed {}: {}", meta_path.filename().string(), e.what()));
  }
  if (std::optional<Bed> exact = restore_exact(csv, info, cfg, geo, log, domain))
    return std::move(*exact);
  return bed_from_particles(csv, info, cfg, geo, log, domain);
}

} // namespace granlift::study
