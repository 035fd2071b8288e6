#include "granlift/study/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "granlift/geometry/distance.hpp"
#include "granlift/io/series.hpp"
#include "granlift/neighbor/cell_list.hpp"
#include "granlift/study/bed.hpp"
#include "granlift/study/packing.hpp"

namespace granlift::study {

namespace {

namespace fs = std::filesystem;

// Uniform in [0, 1) from the top 53 bits: the same numbers on every platform.
double uniform01(std::mt19937_64 &rng) { return double(rng() >> 11) * 0x1.0p-53; }

double grain_volume_mean(const StudyConfig &cfg) {
  const double d = cfg.material.diameter;
  return std::numbers::pi / 6.0 * d * d * d * cfg.study.bulk_sizes().mean_cube();
}

double max_diameter(const StudyConfig &cfg) {
  return cfg.material.diameter * cfg.study.bulk_sizes().largest();
}

std::size_t count_group(const Particles &p, std::uint8_t g) {
  return std::size_t(std::count(p.group.begin(), p.group.end(), g));
}

BedLevels levels_of(const Bed &bed, const StudyGeometry &geo) {
  const Simulation &sim = bed.sim;
  return measure_levels(sim.all_particles(), geo.box, sim.setup().cylinder, kBulk, geo.d, geo.floor,
                        3.0 * geo.d);
}

// Highest top of any grain but the bottom layer (the bottom's top if there are none).
double highest_top(const Particles &p, double floor) {
  double top = floor;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] != kBottom)
      top = std::max(top, p.z[i] + p.radius[i]);
  return top;
}

} // namespace

// A grid of cells at least one largest diameter wide (neighbor/cell_list.hpp) finds the
// neighbours.
Particles random_grains(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, double z_lo,
                        double z_hi, std::size_t wanted) {
  const Particles &p = bed.sim.all_particles();
  const double d = geo.d, dmax = max_diameter(cfg);
  const SizeDistribution sizes = cfg.study.bulk_sizes();
  const double gap = 1e-3 * d; // keep new grains strictly apart
  // The grid spans x, y and [zb, z_hi + dmax], zb = z_lo - dmax.
  const double zb = z_lo - dmax;
  const double lo[3] = {0.0, 0.0, zb}, length[3] = {geo.Lx, geo.Ly, z_hi - zb + dmax};
  int counts[3];
  for (int a = 0; a < 3; ++a)
    counts[a] = std::max(1, int(std::floor(length[a] / dmax)));
  const CellGrid grid = CellGrid::of_counts(lo, length, counts);
  std::vector<std::vector<std::uint32_t>> cells(grid.count());
  std::vector<double> X, Y, Z, Rr;
  const auto add = [&](double x, double y, double z, double r) {
    cells[std::size_t(grid.cell_of(x, y, z))].push_back(std::uint32_t(X.size()));
    X.push_back(x), Y.push_back(y), Z.push_back(z), Rr.push_back(r);
  };
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.z[i] + p.radius[i] > zb)
      add(geo.box.wrap(0, p.x[i]), geo.box.wrap(1, p.y[i]), p.z[i], p.radius[i]);

  const std::optional<Cylinder> &cyl = bed.sim.setup().cylinder;
  Particles out;
  std::uint32_t around[27];
  const std::size_t max_attempts = 50 * wanted + 1000;
  // Drawn anew after each rejected place, the sizes would favour the small grains (a large one
  // is rejected more often: study beds of the experiment's beads so poured had a mean of
  // 0.992 d). Every attempt still draws a size, so that a bed of one size keeps its random
  // stream, and its bits, from before.
  double diam = 0.0; // the grain being placed; 0: none yet
  for (std::size_t attempt = 0; attempt < max_attempts && out.size() < wanted; ++attempt) {
    const double drawn = d * sizes.draw([&] { return uniform01(bed.rng); });
    if (diam == 0.0)
      diam = drawn;
    const double r = 0.5 * diam;
    const double x = geo.Lx * uniform01(bed.rng), y = geo.Ly * uniform01(bed.rng);
    const double z = z_lo + r + (z_hi - z_lo - 2 * r) * uniform01(bed.rng);
    if (cyl) {
      if (cylinder_offset(geo.box, *cyl, x, z).within(cyl->radius + r + gap))
        continue;
    }
    int own[3];
    grid.coords_of(x, y, z, own);
    bool free = true;
    const int count = grid.neighbourhood(own, around);
    for (int c = 0; c < count && free; ++c)
      for (const std::uint32_t j : cells[around[c]]) {
        const double ex = geo.box.min_image(0, x - X[j]), ey = geo.box.min_image(1, y - Y[j]),
                     ez = z - Z[j];
        const double s = r + Rr[j] + gap;
        if (ex * ex + ey * ey + ez * ez < s * s) {
          free = false;
          break;
        }
      }
    if (!free)
      continue;
    add(x, y, z, r);
    const double pos[3] = {x, y, z}, zero[3] = {0, 0, 0};
    out.push_back(bed.info.next_id++, pos, zero, zero, diam, cfg.material.density, kBulk);
    diam = 0.0;
  }
  return out;
}

namespace {

// Remove the fraction c of every mobile grain's velocity and spin: a preparation aid that
// drains the weakly damped vertical mode of the bed (and of a heavy lid on it) in a few of its
// periods instead of dozens. Never used during the drive.
void damp_velocities(Bed &bed, double c) {
  Particles &p = bed.sim.edit_particles();
  const double keep = 1.0 - c;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.group[i] == kBottom)
      continue;
    p.vx[i] *= keep, p.vy[i] *= keep, p.vz[i] *= keep;
    p.wx[i] *= keep, p.wy[i] *= keep, p.wz[i] *= keep;
  }
  bed.sim.particles_changed();
}

} // namespace

StudyGeometry study_geometry(const StudyConfig &cfg) {
  StudyGeometry g;
  const StudySection &s = cfg.study;
  g.d = cfg.material.diameter;
  g.D = s.cylinder_diameter;
  g.R = 0.5 * g.D;
  g.Lx = s.box_d[0] * g.d;
  g.Ly = s.box_d[1] * g.d;
  g.Lz = s.box_d[2] * g.d;
  g.box.hi[0] = g.Lx, g.box.hi[1] = g.Ly, g.box.hi[2] = g.Lz;
  g.cx = 0.5 * g.Lx;
  g.cz = s.axis_height_over_D * g.D;
  g.target_surface = g.cz + s.depth_over_D * g.D;
  g.floor = g.d;
  return g;
}

Bed::Bed(Simulation s, PackingInfo i, std::uint64_t seed) : sim(std::move(s)), info(i), rng(seed) {
  // The study measures pair forces only at the field samples of the drive (its runner asks).
  sim.keep_pair_forces(false);
}

void Bed::step() {
  sim.step();
  particle_steps += double(sim.box_grain_count());
  if (series_every > 0 && sim.step_count() % series_every == 0)
    series += series_row(sim);
}

void Bed::start_series(std::int64_t every) {
  series_every = every;
  series = std::string(kSeriesHeader) + "\n" + series_row(sim);
}

void Bed::run(std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k)
    step();
}

SimulationSetup study_setup(const StudyConfig &cfg, const StudyGeometry &geo) {
  SimulationSetup s;
  s.box = geo.box;
  s.material = cfg.material;
  s.dt = cfg.time.dt;
  s.gravity = {0.0, 0.0, -kGravity};
  s.skin = cfg.neighbor.skin;
  s.largest_radius = 0.5 * max_diameter(cfg);  // the pour's grains to come: one cell grid
  s.groups.assign(3, Group{});
  s.groups[kBulk] = Group{Motion::free, {0, 0, 0}, true};
  s.groups[kBottom] = Group{Motion::prescribed, {0, 0, 0}, true};
  s.groups[kLid] = Group{Motion::lid, {0, 0, 0}, true};
  s.walls.push_back(PlaneWall{0.0, true, 0.0, 0.0});
  return s;
}

Simulation make_study_simulation(const StudyConfig &cfg, const StudyGeometry &geo,
                                 Particles particles, Domain *domain) {
  return Simulation(study_setup(cfg, geo), std::move(particles), domain);
}

Bed make_bottom(const StudyConfig &cfg, const StudyGeometry &geo, Domain *domain) {
  const double d = geo.d;
  const int nx = std::max(1, int(std::floor(geo.Lx / d + 1e-9)));
  const int ny = std::max(1, int(std::floor(geo.Ly / d + 1e-9)));
  const double sx = geo.Lx / nx, sy = geo.Ly / ny;
  std::mt19937_64 rng(cfg.study.seed);
  Particles p;
  std::int64_t id = 0;
  const double zero[3] = {0, 0, 0};
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double pos[3] = {(i + 0.5) * sx, (j + 0.5) * sy,
                             0.5 * d + cfg.study.bottom_jitter_d * d * uniform01(rng)};
      p.push_back(id++, pos, zero, zero, d, cfg.material.density, kBottom);
    }
  PackingInfo info;
  info.bottom_begin = 0;
  info.bottom_end = id;
  info.next_id = id;
  Bed bed(make_study_simulation(cfg, geo, std::move(p), domain), info, cfg.study.seed);
  // The pouring draws continue the bottom's stream from a distinct seed.
  bed.rng.seed(cfg.study.seed ^ 0x9e3779b97f4a7c15ULL);
  bed.start_series(cfg.output.series_every);
  return bed;
}

double energy_per_grain(const Bed &bed, const StudyConfig &cfg) {
  const Particles &p = bed.sim.all_particles();
  const std::size_t mobile = p.size() - count_group(p, kBottom);
  if (mobile == 0)
    return 0.0;
  const double d = cfg.material.diameter;
  const double mgd = sphere_mass(d, cfg.material.density) * kGravity * d;
  // The bottom rests during the preparation, so the total is the mobile grains' energy.
  return bed.sim.kinetic_energy() / (double(mobile) * mgd);
}

namespace {

// One pass of pouring begun: a slab of random grains above the bed, sized for the grains still
// missing below `target_z` (the bed's levels `lv`), its landing time estimated.
void begin_pass(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, double target_z,
                const BedLevels &lv, const std::string &label, PourState &st) {
  const double d = geo.d, dmax = max_diameter(cfg), vmean = grain_volume_mean(cfg);
  const StudySection &s = cfg.study;
  ++st.pass;
  const std::optional<Cylinder> &cyl = bed.sim.setup().cylinder;
  const auto free_volume = [&](double a, double b) {
    double v = geo.Lx * geo.Ly * (b - a);
    if (cyl)
      v -= geo.Ly * disc_area_between(cyl->radius, cyl->cz, a, b);
    return std::max(v, 0.0);
  };
  const double z_lo = highest_top(bed.sim.all_particles(), geo.floor) + 0.25 * d;
  const double z_hi = std::min(geo.Lz - 0.25 * d, z_lo + s.pour_slab_d * d);
  if (z_hi - z_lo < 2 * dmax)
    throw std::runtime_error(fmt::format(
        "{}: no room left to pour: the grains reach {:.2f} d and the box ends at {:.2f} d "
        "(raise study.box_d Lz)",
        label, z_lo / d, geo.Lz / d));
  // Aim a little above the target: the fresh top layer is looser than the bulk, and the bed
  // compacts as it settles.
  const double need = st.phi_est * free_volume(lv.surface, target_z + 0.3 * d) / vmean;
  const double cap = s.pour_fill * free_volume(z_lo, z_hi) / vmean;
  const std::size_t wanted = std::size_t(std::max(1.0, std::ceil(std::min(need, cap))));
  Particles more = random_grains(bed, cfg, geo, z_lo, z_hi, wanted);
  if (more.size() == 0)
    throw std::runtime_error(fmt::format("{}: could not insert any grain in the slab "
                                         "[{:.2f}, {:.2f}] d",
                                         label, z_lo / d, z_hi / d));
  bed.sim.add_particles(more);
  st.in_pass = true;
  st.inserted = std::int64_t(more.size());
  st.wanted = std::int64_t(wanted);
  st.z_lo = z_lo, st.z_hi = z_hi, st.surface_before = lv.surface;
  // Wait for the slab to land: at least the free-fall time from its top to the surface.
  st.fall_steps = std::int64_t(std::ceil(std::sqrt(2.0 * (z_hi - lv.surface) / kGravity) / cfg.time.dt));
  st.steps = 0;
  st.below = 0;
}

// The pass's grains landing: run until the energy per grain has stayed below pour_energy for
// two checks after the free-fall time (or settle_max_steps more, with a warning).
void land_pass(Bed &bed, const StudyConfig &cfg, StudyLog &log, const std::string &label,
               PourState &st) {
  const StudySection &s = cfg.study;
  const std::int64_t check = s.settle_check_every;
  Progress progress(log, fmt::format("{} pass {}", label, st.pass),
                    st.fall_steps + check * s.settle_window);
  while (true) {
    bed.run(check);
    st.steps += check;
    const double e = energy_per_grain(bed, cfg);
    st.below = e < s.pour_energy ? st.below + 1 : 0;
    if (st.steps >= st.fall_steps && st.below >= 2)
      break;
    if (st.steps >= st.fall_steps + s.settle_max_steps) {
      log.warn(fmt::format("{} pass {}: energy per grain still {:.3g} m g d after {} steps", label,
                           st.pass, e, st.steps));
      break;
    }
    progress.update(std::min(st.steps, st.fall_steps + check * s.settle_window - 1),
                    fmt::format("energy {:.2e} m g d", e));
    bed.check_point();
  }
  st.in_pass = false;
}

} // namespace

void pour_to(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, double target_z,
             StudyLog &log, const std::string &label, PourState &st) {
  const double d = geo.d;
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    if (!st.in_pass) {
      const BedLevels lv = levels_of(bed, geo);
      if (lv.bulk_hi - lv.bulk_lo > 2 * d)
        st.phi_est = std::clamp(lv.phi_bulk, 0.45, 0.66);
      if (lv.surface >= target_z - 0.5 * d) {
        const double took =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        log.print("{}: surface at {:.2f} d (target {:.2f} d) after {} pass{}, {} grains, {}", label,
                  lv.surface / d, target_z / d, st.pass, st.pass == 1 ? "" : "es",
                  bed.sim.box_grain_count(), format_duration(took));
        return;
      }
      if (st.pass >= 200)
        throw std::runtime_error(fmt::format("{}: the surface is still at {:.2f} d after 200 "
                                             "passes (target {:.2f} d)",
                                             label, lv.surface / d, target_z / d));
      begin_pass(bed, cfg, geo, target_z, lv, label, st);
    }
    land_pass(bed, cfg, log, label, st);
    log.print("{} pass {}: {} grains inserted in [{:.1f}, {:.1f}] d (wanted {}), {} steps, "
              "surface was {:.2f} d, now {} grains",
              label, st.pass, st.inserted, st.z_lo / d, st.z_hi / d, st.wanted, st.steps,
              st.surface_before / d, bed.sim.box_grain_count());
  }
}

std::size_t insert_cylinder(Bed &bed, const StudyGeometry &geo, StudyLog &log) {
  const Particles &p = bed.sim.all_particles();
  const Cylinder c = geo.cylinder();
  std::vector<std::int64_t> drop;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.group[i] == kBottom)
      continue;
    if (cylinder_offset(geo.box, c, p.x[i], p.z[i]).within(c.radius + p.radius[i]))
      drop.push_back(p.id[i]);
  }
  bed.sim.remove_particles(drop);
  bed.sim.set_cylinder(c);
  bed.info.has_cylinder = true;
  log.print("cylinder: D = {:.4g} m ({:.3g} d) at x = {:.4g} m, z = {:.4g} m ({:.2f} d); "
            "{} overlapping grains removed",
            geo.D, geo.D / geo.d, c.cx, c.cz, c.cz / geo.d, drop.size());
  return drop.size();
}

double place_lid(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log) {
  const Particles &p = bed.sim.all_particles();
  const double d = geo.d, r = 0.5 * d;
  const int nx = std::max(1, int(std::floor(geo.Lx / d + 1e-9)));
  const int ny = std::max(1, int(std::floor(geo.Ly / d + 1e-9)));
  const double sx = geo.Lx / nx, sy = geo.Ly / ny;
  const double rho_lid = cfg.study.lid_density_ratio * cfg.material.density;
  // Only grains near the top can hold a lid sphere up.
  const double top = highest_top(p, geo.floor);
  std::vector<std::size_t> high;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] != kLid && p.z[i] + p.radius[i] > top - 4 * d)
      high.push_back(i);
  const std::optional<Cylinder> &cyl = bed.sim.setup().cylinder;
  Particles lid;
  const double zero[3] = {0, 0, 0};
  bed.info.lid_begin = bed.info.next_id;
  double mass = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = (i + 0.5) * sx, y = (j + 0.5) * sy;
      double z = geo.floor + r;
      for (const std::size_t k : high) {
        const double ex = geo.box.min_image(0, x - p.x[k]), ey = geo.box.min_image(1, y - p.y[k]);
        const double s = r + p.radius[k], rho2 = ex * ex + ey * ey;
        if (rho2 < s * s)
          z = std::max(z, p.z[k] + std::sqrt(s * s - rho2));
      }
      if (cyl) {
        const double ex = cylinder_dx(geo.box, *cyl, x), s = r + cyl->radius;
        if (std::fabs(ex) < s)
          z = std::max(z, cyl->cz + std::sqrt(s * s - ex * ex));
      }
      const double pos[3] = {x, y, z + 0.01 * d};
      lid.push_back(bed.info.next_id++, pos, zero, zero, d, rho_lid, kLid);
      mass += sphere_mass(d, rho_lid);
    }
  bed.info.lid_end = bed.info.next_id;
  if (std::any_of(lid.z.begin(), lid.z.end(), [&](double z) { return z + r > geo.Lz; }))
    throw std::runtime_error(
        fmt::format("the lid does not fit in the box (Lz = {:.2f} d)", geo.Lz / d));
  bed.sim.add_particles(lid);
  const double load = mass * kGravity / (geo.Lx * geo.Ly);
  log.print("lid: {} x {} spheres (spacing {:.4g} d x {:.4g} d), density {:g} rho_g, load {:.4g} "
            "Pa",
            nx, ny, sx / d, sy / d, cfg.study.lid_density_ratio, load);
  return load;
}

SettleResult settle(Bed &bed, const StudyConfig &cfg, double threshold, StudyLog &log,
                    const std::string &label, SettleState &st) {
  const StudySection &s = cfg.study;
  SettleResult res;
  Progress progress(log, label, s.settle_max_steps);
  while (st.steps < s.settle_max_steps) {
    bed.run(s.settle_check_every);
    st.steps += s.settle_check_every;
    res.energy = energy_per_grain(bed, cfg);
    if (res.energy >= threshold && s.settle_damping > 0)
      damp_velocities(bed, s.settle_damping);
    st.recent.push_back(res.energy);
    if (std::int64_t(st.recent.size()) > s.settle_window)
      st.recent.erase(st.recent.begin());
    if (std::int64_t(st.recent.size()) == s.settle_window &&
        *std::max_element(st.recent.begin(), st.recent.end()) < threshold) {
      res.settled = true;
      break;
    }
    progress.update(st.steps,
                    fmt::format("energy {:.2e} m g d (threshold {:.1e})", res.energy, threshold));
    bed.check_point();
  }
  res.steps = st.steps;
  if (!st.recent.empty())
    res.energy = st.recent.back();
  if (res.settled)
    log.print("{}: settled after {} steps ({:.3g} s): kinetic energy per grain {:.2e} m g d < "
              "{:.1e} over the last {} checks",
              label, res.steps, double(res.steps) * cfg.time.dt, res.energy, threshold, s.settle_window);
  else
    log.warn(fmt::format("{}: not settled after {} steps: kinetic energy per grain {:.2e} m g d "
                         "(threshold {:.1e}); going on",
                         label, res.steps, res.energy, threshold));
  log.flush();
  return res;
}

SettleResult settle(Bed &bed, const StudyConfig &cfg, double threshold, StudyLog &log,
                    const std::string &label) {
  SettleState st;
  return settle(bed, cfg, threshold, log, label, st);
}

void switch_off_bulk_gravity(Simulation &sim) {
  sim.groups()[kBulk].gravity = false;
  sim.groups()[kBottom].gravity = false;
  sim.groups()[kLid].gravity = true;
}

void start_drive(Simulation &sim, double U0) {
  for (const std::uint8_t g : {kBottom, kLid}) {
    sim.groups()[g].velocity[0] = U0;
    sim.groups()[g].velocity[1] = 0.0;
    sim.groups()[g].velocity[2] = 0.0;
  }
}

BedMeasure measure_bed(const Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo) {
  const Particles &p = bed.sim.all_particles();
  BedMeasure m;
  const BedLevels lv = measure_levels(p, geo.box, bed.sim.setup().cylinder, kBulk, geo.d,
                                      geo.floor, 3.0 * geo.d);
  m.surface = lv.surface;
  m.phi_bulk = lv.phi_bulk;
  m.rho_bulk = m.phi_bulk * cfg.material.density;
  m.h = m.surface - geo.cz;
  double lid_mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.group[i] == kLid)
      lid_mass += 1.0 / p.inv_mass[i];
  m.lid_load = lid_mass * kGravity / (geo.Lx * geo.Ly);
  // physics.md §3: h~ = h, h + (pi d / 6)(rho*_g / rho), (pi d / 6)(rho*_g / rho); the lid term is
  // its load over rho g, which is exactly (pi d / 6)(rho*_g / rho) for a lattice of spacing d.
  const double h_lid = m.rho_bulk > 0 ? m.lid_load / (m.rho_bulk * kGravity) : 0.0;
  switch (cfg.study.mode) {
  case StudyMode::free_surface:
    m.h_tilde = m.h;
    break;
  case StudyMode::lid:
    m.h_tilde = m.h + h_lid;
    break;
  case StudyMode::lid_no_gravity:
    m.h_tilde = h_lid;
    break;
  }
  m.P0 = m.rho_bulk * kGravity * m.h_tilde;
  m.inertial_number =
      m.P0 > 0 ? (cfg.study.U0 / geo.D) * geo.d / std::sqrt(m.P0 / cfg.material.density) : 0.0;
  m.bulk = count_group(p, kBulk);
  m.bottom = count_group(p, kBottom);
  m.lid = count_group(p, kLid);
  return m;
}

namespace {

// Stage bottom: the bed's first grains, the saved packing or the rough bottom; the next stage.
PrepareStage first_grains(std::optional<Bed> &bed, const StudyConfig &cfg,
                          const StudyGeometry &geo, StudyLog &log,
                          const std::function<void(Bed &)> &on_new_bed, Domain *domain) {
  const bool from_packing = !cfg.study.packing_file.empty();
  if (from_packing) {
    bed.emplace(load_packing(cfg, geo, log, domain));
  } else {
    bed.emplace(make_bottom(cfg, geo, domain));
    log.print("bottom: {} fixed spheres (square lattice, z jitter {:g} d)",
              bed->sim.box_grain_count(), cfg.study.bottom_jitter_d);
  }
  if (on_new_bed)
    on_new_bed(*bed);
  return from_packing ? PrepareStage::lid : PrepareStage::pour_to_axis;
}

// Stage settle: the bed comes to rest, unless it is an exact saved state already.
void settle_bed(Bed &bed, const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log,
                SettleState &st) {
  if (bed.exact_packing) {
    log.print("settle: not needed (the packing is the settled state itself)");
    bed.settled = true;
    return;
  }
  const bool from_packing = !cfg.study.packing_file.empty();
  const char *label = from_packing ? "settle (loaded packing)" : "settle";
  bed.settled = settle(bed, cfg, cfg.study.settle_energy, log, label, st).settled;
  if (!from_packing) {
    const BedMeasure m = measure_bed(bed, cfg, geo);
    log.print("packing: surface {:.2f} d, h = {:.3f} D (target {:.3f}), phi_bulk = {:.4f}",
              m.surface / geo.d, m.h / geo.D, cfg.study.depth_over_D, m.phi_bulk);
  }
}

// The material while the grains are poured: the pouring's friction and rolling friction.
Material pouring_material(const StudyConfig &cfg) {
  Material m = cfg.material;
  m.friction = cfg.study.pour_friction;
  m.rolling_friction = cfg.study.pour_rolling_friction;
  return m;
}

} // namespace


void prepare_bed(std::optional<Bed> &bed, const StudyConfig &cfg, const StudyGeometry &geo,
                 StudyLog &log, PrepareState &st, const std::function<void(Bed &)> &on_new_bed,
                 Domain *domain) {
  while (st.stage != PrepareStage::done) {
    PrepareStage next = PrepareStage::done;
    if (bed)  // the pouring's friction until the lid, the material's from then on
      bed->sim.set_material(st.stage < PrepareStage::lid ? pouring_material(cfg) : cfg.material);
    switch (st.stage) {
    case PrepareStage::bottom:
      next = first_grains(bed, cfg, geo, log, on_new_bed, domain);
      break;
    case PrepareStage::pour_to_axis:
      pour_to(*bed, cfg, geo, geo.cz, log, "pour to the axis", st.pour);
      next = PrepareStage::insert_cylinder;
      break;
    case PrepareStage::insert_cylinder:
      insert_cylinder(*bed, geo, log);
      next = PrepareStage::pour_to_h;
      break;
    case PrepareStage::pour_to_h:
      pour_to(*bed, cfg, geo, geo.target_surface, log, "pour to h", st.pour);
      next = PrepareStage::lid;
      break;
    case PrepareStage::lid:
      if (has_lid(cfg.study.mode) && !bed->info.has_lid()) {
        place_lid(*bed, cfg, geo, log);
        bed->exact_packing = false;
      }
      next = PrepareStage::settle;
      break;
    case PrepareStage::settle:
      settle_bed(*bed, cfg, geo, log, st.settle);
      break;
    case PrepareStage::done:
      break;
    }
    st = PrepareState{next, PourState{}, SettleState{}};
  }
}

Bed prepare_bed(const StudyConfig &cfg, const StudyGeometry &geo, StudyLog &log) {
  std::optional<Bed> bed;
  PrepareState st;
  prepare_bed(bed, cfg, geo, log, st);
  return std::move(*bed);
}

} // namespace granlift::study
