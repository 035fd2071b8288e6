#include "granlift/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_set>

#include <fmt/format.h>

#include "granlift/contact/hertz_mindlin.hpp"
#include "granlift/geometry/distance.hpp"
#include "granlift/integrate/verlet.hpp"

namespace granlift {

namespace {
struct Timer {
  double &acc;
  double t0 = omp_get_wtime();
  ~Timer() { acc += omp_get_wtime() - t0; }
};
} // namespace

Simulation::Simulation(SimulationSetup setup, Particles particles, Domain *domain)
    : setup_(std::move(setup)), domain_(domain), p_(std::move(particles)) {
  if (setup_.skin <= 0) setup_.skin = 0.1 * setup_.material.diameter;
  if (setup_.groups.empty()) setup_.groups.push_back(Group{});
  if (domain_) {
    if (!setup_.spatial_sort)
      throw std::invalid_argument("a box cut over several parts sorts its grains by cell "
                                  "(spatial_sort)");
  }
  check_particles(p_);
  bodies_.walls = setup_.walls;
  bodies_.has_cylinder = setup_.cylinder.has_value();
  if (bodies_.has_cylinder) bodies_.cylinder = *setup_.cylinder;
  if (bodies_.count() > kMaxBodies)
    throw std::invalid_argument("at most " + std::to_string(kMaxBodies) + " rigid bodies");
  body_hist_.resize(bodies_.count());
  for (auto &h : body_hist_) h.resize(p_.size());
  refresh_particle_kinds();
  rebuild();
  compute_forces(false);
}

Simulation::Simulation(SimulationSetup setup, SimulationState state, Domain *domain)
    : setup_(std::move(setup)), domain_(domain), p_(std::move(state.particles)) {
  if (setup_.skin <= 0) setup_.skin = 0.1 * setup_.material.diameter;
  setup_.groups = std::move(state.groups);
  setup_.walls = std::move(state.walls);
  setup_.cylinder = state.cylinder;
  check_particles(p_);
  bodies_.walls = setup_.walls;
  bodies_.has_cylinder = setup_.cylinder.has_value();
  if (bodies_.has_cylinder) bodies_.cylinder = *setup_.cylinder;
  const std::size_t n = p_.size();
  const auto bad = [](const std::string &what) {
    return std::invalid_argument("inconsistent simulation state: " + what);
  };
  if (bodies_.count() > kMaxBodies) throw bad("too many rigid bodies");
  if (state.body_history.size() != bodies_.count()) throw bad("one body history per body");
  for (auto &h : state.body_history)
    if (field_of_wrong_length(h, n)) throw bad("body history of the wrong length");
  const PairTopology &t = state.pairs.topo;
  const std::size_t m = t.j.size();
  if (t.offset.size() != n + 1 || t.offset.front() != 0 || t.offset.back() != m ||
      t.i.size() != m || t.image.size() != m || field_of_wrong_length(state.pairs.contacts, m))
    throw bad("pair list arrays of the wrong length");
  for (std::size_t q = 0; q < m; ++q)
    if (t.i[q] >= n || t.j[q] >= n || t.image[q] >= 9)
      throw bad("pair list index out of range");
  for (std::size_t i = 0; i < n; ++i)
    if (t.offset[i] > t.offset[i + 1])
      throw bad("pair list offsets not ascending");
  if (state.ref_x.size() != n || state.ref_y.size() != n || state.ref_z.size() != n)
    throw bad("reference positions of the wrong length");
  body_hist_ = std::move(state.body_history);
  for (auto &h : body_hist_) h.known_zero.clear();
  body_forces_ = state.body_forces;
  forces_summed_ = false;  // summed again from the body histories, as the run never stopped
  list_ = std::move(state.pairs);
  list_.reschedule();
  ref_x_ = std::move(state.ref_x);
  ref_y_ = std::move(state.ref_y);
  ref_z_ = std::move(state.ref_z);
  step_ = state.step;
  rebuilds_ = state.rebuilds;
  pair_contacts_ = state.pair_contacts;
  refresh_particle_kinds();
  if (domain_) {
    if (!setup_.spatial_sort)
      throw std::invalid_argument("a box cut over several parts sorts its grains by cell "
                                  "(spatial_sort)");
    deal_out_state();
  }
}

void Simulation::keep_rows(const std::vector<std::uint32_t> &rows, bool refs) {
  permute_grains(p_, body_hist_, rows);
  if (refs)
    for (std::vector<double> *r : {&ref_x_, &ref_y_, &ref_z_}) {
      std::vector<double> kept(rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k)
        kept[k] = (*r)[rows[k]];
      r->swap(kept);
    }
  index_valid_ = false;
}

void Simulation::take_part_rows(const PartRows &rows) {
  owned_ = rows.owned;
  interior_ = rows.interior;
  double n = double(owned_.size());
  domain_->sum_over_parts(std::span(&n, 1));
  box_grains_ = std::size_t(n);
}

const Particles &Simulation::all_particles() const {
  finish_kick();
  if (!domain_) return p_;
  std::vector<std::uint32_t> own(owned_.size());
  std::iota(own.begin(), own.end(), std::uint32_t(owned_.begin));
  std::vector<BodyHistory> none;
  all_ = p_;
  permute_grains(all_, none, own);
  domain_->gather(all_, none);
  return all_;
}

void Simulation::deal_out_state() {
  const std::vector<HistoryEntry> saved = save_history(list_, p_.id.data());
  keep_rows(domain_->first_rows(grid_, ref_x_.data(), ref_y_.data(), ref_z_.data(), p_.size()),
            true);
  distributed_ = true;
  species_ = assign_species(p_, setup_.material);
  // The rows are in the cell order of the reference positions (the last rebuild's sort).
  const std::size_t n = p_.size();
  cells_.build(grid_, ref_x_.data(), ref_y_.data(), ref_z_.data(), n);
  for (std::size_t k = 0; k < n; ++k)
    if (cells_.order[k] != k)
      throw std::invalid_argument("inconsistent simulation state: the grains are not in the cell "
                                  "order of their reference positions");
  take_part_rows(domain_->settle(grid_, p_, ref_x_.data(), ref_y_.data(), ref_z_.data()));
  list_.build(setup_.box, grid_, cells_, ref_x_.data(), ref_y_.data(), ref_z_.data(),
              p_.radius.data(), n, setup_.skin, owned_);
  restore_history(list_, p_.id.data(), saved);
  pair_contacts_ = touching_pairs(p_, list_.topo);  // as a pass over this list counts them
}

void Simulation::gather_state(SimulationState &s) const {
  std::vector<std::uint32_t> own(owned_.size());
  for (std::size_t k = 0; k < own.size(); ++k)
    own[k] = std::uint32_t(owned_.begin + k);
  permute_grains(s.particles, s.body_history, own);
  std::vector<double> refs;
  for (const std::uint32_t i : own)
    refs.insert(refs.end(), {ref_x_[i], ref_y_[i], ref_z_[i]});
  std::vector<HistoryEntry> springs = save_history(list_, p_.id.data());
  domain_->gather(s.particles, s.body_history);
  domain_->gather(refs);
  domain_->gather(springs);
  const std::size_t n = s.particles.size();
  s.ref_x.resize(n), s.ref_y.resize(n), s.ref_z.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    s.ref_x[i] = refs[3 * i], s.ref_y[i] = refs[3 * i + 1], s.ref_z[i] = refs[3 * i + 2];
  // The one-process list: the pairs listed from the reference positions (where the last rebuild
  // listed them), their springs by id.
  CellList cells;
  cells.build(grid_, s.ref_x.data(), s.ref_y.data(), s.ref_z.data(), n);
  s.pairs.build(setup_.box, grid_, cells, s.ref_x.data(), s.ref_y.data(), s.ref_z.data(),
                s.particles.radius.data(), n, setup_.skin);
  restore_history(s.pairs, s.particles.id.data(), springs);
  s.pair_contacts = touching_pairs(s.particles, s.pairs.topo);
}

void Simulation::finish_kick() const {
  if (!kick_pending_)
    return;
  publish_loads(p_, scratch_.load);
  kick(p_, setup_.groups, 0.5 * setup_.dt);
  kick_pending_ = false;
}

SimulationState Simulation::state() const {
  finish_kick();
  SimulationState s;
  s.step = step_;
  s.rebuilds = rebuilds_;
  s.pair_contacts = pair_contacts_;
  s.groups = setup_.groups;
  s.walls = setup_.walls;
  s.cylinder = setup_.cylinder;
  s.particles = p_;
  s.body_history = body_hist_;
  s.body_forces = body_totals();
  if (domain_) {  // the pair list and reference positions: the whole box's, made from the parts'
    gather_state(s);
    return s;
  }
  s.pairs = list_;
  s.ref_x = ref_x_;
  s.ref_y = ref_y_;
  s.ref_z = ref_z_;
  return s;
}

void Simulation::check_particles(const Particles &p) const {
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.id[i] < 0 || p.id[i] > std::int64_t(0xffffffff))
      throw std::invalid_argument("particle id " + std::to_string(p.id[i]) +
                                  " outside [0, 2^32)");
    if (p.group[i] >= setup_.groups.size())
      throw std::invalid_argument("particle " + std::to_string(p.id[i]) + " has unknown group " +
                                  std::to_string(p.group[i]));
  }
}

void Simulation::refresh_particle_kinds() {
  species_ = assign_species(p_, setup_.material);
  double largest = 0;
  for (double r : p_.radius) largest = std::max(largest, r);
  size_grid(largest);
  index_valid_ = false;
}

void Simulation::size_grid(double largest_radius) {
  max_radius_ = std::max({0.5 * setup_.material.diameter, setup_.largest_radius, largest_radius});
  if (domain_) domain_->max_over_parts(std::span(&max_radius_, 1));  // one grid for every part
  grid_ = CellGrid::make(setup_.box, 2 * max_radius_ + setup_.skin);
}

void Simulation::add_particles(const Particles &more) {
  before_change();
  check_particles(more);
  for (std::size_t k = 0; k < more.size(); ++k)
    if (index_of_or_none(more.id[k]))
      throw std::invalid_argument("particle id " + std::to_string(more.id[k]) + " already exists");
  if (domain_) {  // every part is given the same grains; each keeps its own and its ghosts
    double largest = max_radius_;
    for (double r : more.radius) largest = std::max(largest, r);
    size_grid(largest);
    rebuild_part(nullptr, more);
    compute_forces(false);
    return;
  }
  const std::vector<HistoryEntry> saved = save_history(list_, p_.id.data());
  p_.append(more);
  for (auto &h : body_hist_) h.resize(p_.size());
  refresh_particle_kinds();
  rebuild_with(saved);
  compute_forces(false);
}

void Simulation::remove_particles(const std::vector<std::int64_t> &ids) {
  before_change();
  if (ids.empty()) return;
  if (domain_) {
    remove_on_part(ids);
    return;
  }
  const std::vector<HistoryEntry> saved = save_history(list_, p_.id.data());
  std::vector<char> drop(p_.size(), 0);
  for (std::int64_t id : ids) drop[index_of(id)] = 1;
  std::vector<std::uint32_t> keep;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (!drop[i]) keep.push_back(std::uint32_t(i));
  permute_grains(p_, body_hist_, keep);
  refresh_particle_kinds();
  rebuild_with(saved);
  compute_forces(false);
}

void Simulation::remove_on_part(const std::vector<std::int64_t> &ids) {
  const std::unordered_set<std::int64_t> gone(ids.begin(), ids.end());
  std::vector<std::uint32_t> own;
  double found = 0, radius = 0;
  for (std::size_t i = owned_.begin; i < owned_.end; ++i) {
    if (gone.count(p_.id[i])) {
      ++found;
      continue;
    }
    own.push_back(std::uint32_t(i));
    radius = std::max(radius, p_.radius[i]);
  }
  domain_->sum_over_parts(std::span(&found, 1));
  if (found != double(gone.size()))
    throw std::out_of_range("remove_particles: " + std::to_string(gone.size() - std::size_t(found)) +
                            " of the ids name no particle");
  size_grid(radius);  // of the grains that remain, as one process would have it
  rebuild_part(&own);
  compute_forces(false);
}

void Simulation::set_cylinder(std::optional<Cylinder> cylinder) {
  before_change();
  setup_.cylinder = cylinder;
  bodies_.has_cylinder = cylinder.has_value();
  if (cylinder) bodies_.cylinder = *cylinder;
  body_hist_.resize(bodies_.count());
  if (bodies_.has_cylinder) {
    body_hist_.back() = BodyHistory{};
    body_hist_.back().resize(p_.size());
  }
  compute_forces(false);
}

void Simulation::set_material(const Material &m) {
  if (m == setup_.material) return;
  before_change();
  setup_.material = m;
  species_ = assign_species(p_, setup_.material);
}

void Simulation::particles_changed() {
  before_change();
  if (!list_rows_are_grains())
    throw std::invalid_argument(
        "edit_particles() must not change the number of grains: use add_particles() or "
        "remove_particles()");
  check_particles(p_);
  refresh_particle_kinds();
  if (domain_) {  // every part made the same edit of its rows: its ghosts come anew from owners
    rebuild_part();
    compute_forces(false);
    return;
  }
  // The edit may have reordered the grains or changed their ids: the springs go by id pair.
  rebuild_with(save_history(list_, p_.id.data()));
  compute_forces(false);
}

template <class F> void Simulation::with_coefficients(F &&f) {
  const bool linear = setup_.material.law == ContactLaw::linear;
  const bool rolling = setup_.material.rolling_friction > 0.0;
  if (species_.count() == 1) {
    f(UniformCoefficients{species_.grain[0], species_.wall[0], linear, rolling});
  } else if (species_.count() > 1) {
    f(SpeciesCoefficients{species_.grain.data(), species_.wall.data(), p_.species.data(),
                          species_.count(), linear, rolling});
  } else {
    f(PairwiseCoefficients(setup_.material, p_.radius.data(), p_.inv_mass.data()));
  }
}

template <class Coef>
void Simulation::start_block(const Coef &coef, double history_dt, bool drift, bool measure,
                             std::size_t i0, std::size_t i1, std::size_t block, double spent[2]) {
  const bool timed = omp_get_thread_num() == 0;
  const double t0 = timed ? omp_get_wtime() : 0.0;
  // The last step's closing half-kick with this one's opening half, or, if someone looked at
  // the state in between (finish_kick: the closing kick is done), the opening half alone.
  // On a part, the pass drifts its interior rows (drift_sent_rows did the others).
  const std::size_t d0 = domain_ ? std::clamp(interior_.begin, i0, i1) : i0,
                    d1 = domain_ ? std::clamp(interior_.end, d0, i1) : i1;
  if (drift)
    block_drift_[block] = drift_rows(d0, d1, measure);
  const double t1 = timed ? omp_get_wtime() : 0.0;
  const auto bodies_of_rows = [&](std::size_t a, std::size_t b, BodyForces &totals) {
    body_rows(p_, setup_.box, bodies_, body_hist_, setup_.groups, setup_.gravity.data(), coef,
              history_dt, scratch_.load.data(), a, b, totals);
  };
  if (!domain_) {
    bodies_of_rows(i0, i1, block_forces_[block]);
  } else {
    // A ghost's load is its owner's business (its motion comes from there): it starts at zero
    // and gathers what its pairs give it, unused.
    const std::size_t a = std::clamp(owned_.begin, i0, i1), b = std::clamp(owned_.end, i0, i1);
    std::fill(scratch_.load.begin() + std::ptrdiff_t(i0), scratch_.load.begin() + std::ptrdiff_t(a),
              GrainLoad{});
    bodies_of_rows(a, b, block_forces_[block]);
    std::fill(scratch_.load.begin() + std::ptrdiff_t(b), scratch_.load.begin() + std::ptrdiff_t(i1),
              GrainLoad{});
  }
  if (timed) {
    spent[0] += t1 - t0;
    spent[1] += omp_get_wtime() - t1;
  }
}

// The largest acceleration of the new forces, for the next step's skin test.
void Simulation::finish_block(std::size_t i0, std::size_t i1, std::size_t block) {
  if (domain_) {  // a ghost's load is not its force
    i0 = std::clamp(owned_.begin, i0, i1);
    i1 = std::clamp(owned_.end, i0, i1);
  }
  double a2 = 0.0;
  for (std::size_t i = i0; i < i1; ++i) {
    const GrainLoad &l = scratch_.load[i];
    const double f2 = l.f[0] * l.f[0] + l.f[1] * l.f[1] + l.f[2] * l.f[2];
    a2 = std::max(a2, f2 * p_.inv_mass[i] * p_.inv_mass[i]);
  }
  block_accel2_[block] = a2;
}

void Simulation::compute_forces(bool advance_history, bool drift, bool measure) {
  // Between steps (a new particle set, edited velocities) the forces are refreshed for the new
  // state without advancing the springs a second time for the same step: history dt = 0.
  const double history_dt = advance_history ? setup_.dt : 0.0;
  // Walls may have been given new velocities between steps.
  for (std::size_t k = 0; k < bodies_.walls.size(); ++k) bodies_.walls[k] = setup_.walls[k];
  // The bodies and gravity start each block's loads inside the pair pass (while its rows are in
  // cache); their contacts are counted per block of the list (and over the parts), their forces
  // summed from the body histories when asked (body_totals).
  const std::size_t nb = list_.schedule.block_count();
  block_forces_.assign(nb, BodyForces{});
  block_drift_.assign(nb, DriftStats{});
  block_accel2_.assign(nb, 0.0);
  for (BodyHistory &bh : body_hist_)
    bh.known_zero.resize(p_.size(), 0);
  double spent[2] = {0, 0}; // thread 0's time in the drift and the bodies (the profile's split)
  with_coefficients([&](const auto &coef) {
    BlockHooks hooks;
    hooks.start = [&](std::size_t i0, std::size_t i1, std::size_t block) {
      start_block(coef, history_dt, drift, measure, i0, i1, block, spent);
    };
    hooks.finish = [&](std::size_t i0, std::size_t i1, std::size_t block) {
      finish_block(i0, i1, block);
    };
    const double t0 = omp_get_wtime();
    pair_contacts_ = pair_forces(p_, list_, coef, history_dt, scratch_, hooks);
    times_.pair_forces += omp_get_wtime() - t0 - spent[0] - spent[1];
  });
  body_forces_ = sum_body_counts(block_forces_);
  if (domain_) sum_contacts_over_parts(*domain_, body_forces_);
  forces_summed_ = false;
  last_accel2_ = 0.0;
  for (double a2 : block_accel2_) last_accel2_ = std::max(last_accel2_, a2);
  times_.bodies += spent[1];
  times_.integrate += spent[0];
  // Inside a step the closing kick copies the loads into the particles.
  if (!advance_history) publish_loads(p_, scratch_.load);
  // compute_forces(true) runs inside step(), before the step count moves on.
  pair_forces_step_ = scratch_.keep_pair_forces ? step_ + (advance_history ? 1 : 0) : -1;
}

void Simulation::step() {
  const double dt = setup_.dt, h = 0.5 * dt, half_skin = 0.5 * setup_.skin;
  // The list holds every pair closer than r_i + r_j + skin at its build: valid while no grain
  // has moved more than skin/2. This step drifts each grain by dt |v| with v = v_last + dt a
  // (the pending closing half-kick and the opening one; an imposed velocity is the one of the
  // last drift, since groups() finishes the kick before any change), so the largest displacement
  // grows by at most dt (|v_last| + dt |a|) at the fastest and most accelerated grains: `grow`,
  // added to moved_bound_ (with room for rounding). Where that bound leaves the list valid, the
  // pair pass kicks and drifts each block of grains just before its pairs reach them (one pass over
  // the grains instead of two); otherwise (the first step, a step after a change of the grains,
  // groups or bodies, the step before a rebuild) the whole drift comes first, then the exact
  // test. A look at the state in between (finish_kick) keeps the bound: the next step's drift then
  // does the opening half-kick alone.
  // A drifting step measures the exact displacements only every measure_every_ steps and
  // whenever the bound might not let the next step drift (reading the reference positions is a
  // stream of its own). Every path gives the same bits and rebuilds at the same steps.
  const double grow = dt * (std::sqrt(last_drift_.speed2) + dt * std::sqrt(last_accel2_));
  const auto within = [&](double moved) { return moved * (1.0 + 1e-9) < half_skin; };
  const bool fuse = fuse_drift_ && fusable_ && within(moved_bound_ + grow);
  if (fuse) {
    const bool measure = unmeasured_ + 1 >= measure_every_ || !within(moved_bound_ + 2.0 * grow);
    if (domain_)
      drift_sent_rows(measure);
    compute_forces(true, true, measure);
    last_drift_ = max_of(block_drift_);
    if (domain_) {
      last_drift_ = max_of(last_drift_, sent_drift_);
      motion_over_parts();
    }
    if (measure) {
      if (last_drift_.moved2 > half_skin * half_skin)
        throw std::logic_error("a grain moved further than the skin test's bound allows");
      moved_bound_ = std::sqrt(last_drift_.moved2);
      unmeasured_ = 0;
    } else {
      moved_bound_ = (moved_bound_ + grow) * (1.0 + 1e-9);
      ++unmeasured_;
    }
    ++fused_steps_;
  } else {
    if (domain_) {
      last_drift_ = drift_part();
    } else {
      // The previous step's closing half-kick, if pending, goes with this one's opening half.
      Timer t{times_.integrate};
      last_drift_ = kick_pending_ ? kick_kick_drift(p_, setup_.groups, h, dt, ref_x_.data(),
                                                    ref_y_.data(), ref_z_.data(), scratch_.load)
                                  : kick_drift(p_, setup_.groups, h, dt, ref_x_.data(),
                                               ref_y_.data(), ref_z_.data());
      kick_pending_ = false;
    }
    if (last_drift_.moved2 > half_skin * half_skin) {
      rebuild_same_grains();
      last_drift_.moved2 = 0.0;  // the list's reference positions are the current ones
    }
    moved_bound_ = std::sqrt(last_drift_.moved2);
    unmeasured_ = 0;
    compute_forces(true);
    if (domain_)
      motion_over_parts();
  }
  kick_pending_ = true; // the closing half-kick: finish_kick() or the next step
  fusable_ = true;
  ++step_;
}

void Simulation::run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) step();
}

void Simulation::rebuild() {
  before_change();
  rebuild_same_grains();
}

void Simulation::rebuild_with(const std::vector<HistoryEntry> &saved) {
  Timer t{times_.rebuild};
  sort_and_list();
  restore_history(list_, p_.id.data(), saved);
}

void Simulation::rebuild_same_grains() {
  if (domain_) {
    rebuild_part();
    return;
  }
  if (!list_rows_are_grains())
    throw std::logic_error("the pair list's rows are not the grains' (the particle set changed "
                           "without particles_changed())");
  Timer t{times_.rebuild};
  const RowSprings saved = save_row_springs(list_);
  const std::vector<std::uint32_t> new_row = sort_and_list();
  restore_row_springs(list_, saved, new_row.data());
}

void Simulation::rebuild_part(const std::vector<std::uint32_t> *own, const Particles &added) {
  Timer t{times_.rebuild};
  const auto wrap = [&](Particles &p) {  // the columns, hence the owners, of wrapped x
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = setup_.box.wrap(0, p.x[i]);
      p.y[i] = setup_.box.wrap(1, p.y[i]);
    }
  };
  wrap(p_);
  std::vector<HistoryEntry> saved;
  if (!list_.topo.offset.empty())
    saved = save_history(list_, p_.id.data());
  if (distributed_) {
    std::vector<std::uint32_t> all_own;
    if (!own)
      for (std::size_t i = owned_.begin; i < owned_.end; ++i)
        all_own.push_back(std::uint32_t(i));
    Particles more = added;
    wrap(more);
    domain_->redistribute(grid_, p_, body_hist_, saved, own ? *own : all_own, more);
  } else {  // every part holds every grain
    keep_rows(domain_->first_rows(grid_, p_.x.data(), p_.y.data(), p_.z.data(), p_.size()), false);
    distributed_ = true;
  }
  species_ = assign_species(p_, setup_.material);
  sort_grains();
  take_part_rows(domain_->settle(grid_, p_, p_.x.data(), p_.y.data(), p_.z.data()));
  list_grains(owned_);  // no pair between two ghosts: their forces are their owners' business
  restore_history(list_, p_.id.data(), saved);
}

DriftStats Simulation::drift_rows(std::size_t i0, std::size_t i1, bool measure) {
  const double dt = setup_.dt, h = 0.5 * dt;
  const double *rx = measure ? ref_x_.data() : nullptr;
  return kick_pending_ ? kick_kick_drift_rows(p_, setup_.groups, h, dt, rx, ref_y_.data(),
                                              ref_z_.data(), scratch_.load.data(), i0, i1)
                       : kick_drift_rows(p_, setup_.groups, h, dt, rx, ref_y_.data(),
                                         ref_z_.data(), i0, i1);
}

DriftStats Simulation::drift_part() {
  Timer t{times_.integrate};
  constexpr std::size_t kChunk = 2048;
  const std::size_t chunks = (owned_.size() + kChunk - 1) / kChunk;
  std::vector<DriftStats> parts(chunks);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    const std::size_t i0 = owned_.begin + c * kChunk, i1 = std::min(owned_.end, i0 + kChunk);
    parts[c] = drift_rows(i0, i1, true);
  }
  kick_pending_ = false;
  DriftStats d = max_of(parts);
  domain_->update_ghosts(p_);
  double both[2] = {d.moved2, d.speed2};
  domain_->max_over_parts(both);
  return {both[0], both[1]};
}

void Simulation::drift_sent_rows(bool measure) {
  Timer t{times_.integrate};
  sent_drift_ = max_of(drift_rows(owned_.begin, interior_.begin, measure),
                       drift_rows(interior_.end, owned_.end, measure));
  domain_->update_ghosts(p_);
}

void Simulation::motion_over_parts() {
  double m[3] = {last_drift_.moved2, last_drift_.speed2, last_accel2_};
  domain_->max_over_parts(m);
  last_drift_ = {m[0], m[1]};
  last_accel2_ = m[2];
}

std::vector<std::uint32_t> Simulation::sort_and_list() {
  std::vector<std::uint32_t> new_row = sort_grains();
  list_grains();
  return new_row;
}

std::vector<std::uint32_t> Simulation::sort_grains() {
  for (auto &h : body_hist_) h.known_zero.clear();  // the grains are about to be reordered
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] = setup_.box.wrap(0, p_.x[i]);
    p_.y[i] = setup_.box.wrap(1, p_.y[i]);
  }
  cells_.build(grid_, p_.x.data(), p_.y.data(), p_.z.data(), n);
  std::vector<std::uint32_t> new_row(n);
  for (std::size_t k = 0; k < n; ++k) new_row[k] = std::uint32_t(k);
  if (setup_.spatial_sort) {
    permute_grains(p_, body_hist_, cells_.order);
    std::vector<std::uint32_t> cell(n);
    for (std::size_t k = 0; k < n; ++k) {
      cell[k] = cells_.cell[cells_.order[k]];
      new_row[cells_.order[k]] = std::uint32_t(k);
    }
    cells_.cell.swap(cell);
    for (std::size_t k = 0; k < n; ++k) cells_.order[k] = std::uint32_t(k);
    index_valid_ = false;
  }
  return new_row;
}

void Simulation::list_grains(RowRange rows) {
  list_.build(setup_.box, grid_, cells_, p_.x.data(), p_.y.data(), p_.z.data(),
              p_.radius.data(), p_.size(), setup_.skin, rows);
  ref_x_ = p_.x;
  ref_y_ = p_.y;
  ref_z_ = p_.z;
  ++rebuilds_;
}

std::int64_t Simulation::pair_contacts() const {
  if (!domain_)
    return pair_contacts_;
  // The pass counted every listed pair; those listed on the ghost rows (before and after the own
  // ones) are counted by their row grain's owner.
  double n = double(pair_contacts_ - touching_pairs(p_, list_.topo, {0, owned_.begin}) -
                    touching_pairs(p_, list_.topo, {owned_.end, p_.size()}));
  domain_->sum_over_parts(std::span(&n, 1));
  return std::int64_t(n);
}

const BodyForces &Simulation::body_totals() const {
  if (forces_summed_) return body_forces_;
  std::vector<double> lists;
  const OwnedRows own = owned_rows();
  append_body_contacts(body_hist_, own.begin, own.end, lists);
  if (domain_) domain_->gather(lists);  // in part order: the one-process rows
  sum_body_contacts(lists, body_hist_.size(), body_forces_);
  forces_summed_ = true;
  return body_forces_;
}

std::array<double, 3> Simulation::cylinder_force() const {
  if (!bodies_.has_cylinder) return {0, 0, 0};
  return body_totals().force[bodies_.walls.size()];
}

std::int64_t Simulation::cylinder_contacts() const {
  return bodies_.has_cylinder ? body_forces_.contacts[bodies_.walls.size()] : 0;
}

namespace {
// Sum over fixed blocks in block order: the same bits whatever the thread count.
constexpr std::size_t kSumBlock = 512;
template <class F> double block_sum(std::size_t n, F &&term) {
  const std::size_t nb = (n + kSumBlock - 1) / kSumBlock;
  std::vector<double> part(nb, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nb; ++b) {
    double s = 0.0;
    for (std::size_t i = b * kSumBlock; i < std::min(n, (b + 1) * kSumBlock); ++i)
      s += term(i);
    part[b] = s;
  }
  double total = 0.0;
  for (double s : part) total += s;
  return total;
}
} // namespace

namespace {

std::string grain_at(const Particles &p, std::size_t i) {
  return fmt::format("grain {} at ({:.6g}, {:.6g}, {:.6g}) m", p.id[i], p.x[i], p.y[i], p.z[i]);
}
std::string velocity_of(const Particles &p, std::size_t i) {
  return fmt::format("velocity ({:.3g}, {:.3g}, {:.3g}) m/s", p.vx[i], p.vy[i], p.vz[i]);
}

// Non-finite values and grains out of the box (r.failure), and the fastest grain (returned),
// among the grains of `rows`.
std::size_t scan_grains(const Particles &p, const Box &box, StateReport &r, RowRange rows) {
  std::size_t fastest = rows.begin;
  const std::string head = fmt::format("step {}: ", r.step);
  for (std::size_t i = rows.begin; i < rows.end && !r.failure; ++i) {
    const double v[] = {p.x[i],  p.y[i],  p.z[i],  p.vx[i], p.vy[i], p.vz[i],
                        p.wx[i], p.wy[i], p.wz[i], p.fx[i], p.fy[i], p.fz[i]};
    if (!std::all_of(std::begin(v), std::end(v), [](double a) { return std::isfinite(a); }))
      r.failure = head + "non-finite position, velocity, spin or force of " + grain_at(p, i) +
                  ", " + velocity_of(p, i);
    else if (p.z[i] < box.lo[2] || p.z[i] > box.hi[2])
      r.failure = head + fmt::format("{} left the box through a wall (z from {:.6g} to {:.6g} "
                                     "m), {}",
                                     grain_at(p, i), box.lo[2], box.hi[2], velocity_of(p, i));
    const double speed = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    if (speed > r.max_speed) r.max_speed = speed, fastest = i;
  }
  return fastest;
}

// The deepest contact, as a fraction of the smaller diameter (of the grain's, with a body), of
// the pairs listed on the rows `rows` and their grains' contacts with the bodies.
void deepest_contact(const Particles &p, const SimulationSetup &setup, const PairTopology &topo,
                     StateReport &r, RowRange rows) {
  const auto deeper = [&](double fraction, auto &&describe) {
    if (fraction > r.peak_overlap)
      r.peak_overlap = fraction, r.peak_contact = describe();
  };
  for (std::size_t i = rows.begin; i < rows.end; ++i)
    for (std::uint32_t q = topo.offset[i]; q < topo.offset[i + 1]; ++q) {
      const std::uint32_t j = topo.j[q];
      const double dx = p.x[i] - p.x[j] + topo.shift_x[topo.image[q]];
      const double dy = p.y[i] - p.y[j] + topo.shift_y[topo.image[q]];
      const double dz = p.z[i] - p.z[j];
      const double overlap = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      deeper(overlap / (2.0 * std::min(p.radius[i], p.radius[j])),
             [&] { return fmt::format("between {} and {}", grain_at(p, i), grain_at(p, j)); });
    }
  for (std::size_t i = rows.begin; i < rows.end; ++i) {
    const double diameter = 2.0 * p.radius[i];
    for (std::size_t k = 0; k < setup.walls.size(); ++k) {
      const PlaneWall &w = setup.walls[k];
      deeper((p.radius[i] - wall_gap(w, p.z[i])) / diameter, [&] {
        return fmt::format("with wall {} (z = {:.6g} m) of {}", k, w.height, grain_at(p, i));
      });
    }
    if (setup.cylinder) {
      const Cylinder &c = *setup.cylinder;
      const AxisOffset o = cylinder_offset(setup.box, c, p.x[i], p.z[i]);
      deeper((c.radius + p.radius[i] - o.dist()) / diameter,
             [&] { return fmt::format("with the cylinder of {}", grain_at(p, i)); });
    }
  }
}

} // namespace

StateReport Simulation::inspect(double max_overlap_fraction) const {
  finish_kick();
  // On a part, each stage's findings over all parts: the first part's failure (the rows are in
  // part order, so the one-process run's first), the part's description that holds the maximum.
  const auto first_of_parts = [&](std::optional<std::string> &text) {
    if (!domain_) return;
    std::string t = domain_->first_text(text.value_or(""));
    text = t.empty() ? std::nullopt : std::optional<std::string>(std::move(t));
  };
  const auto most_of_parts = [&](double &v, std::string &what) {
    if (!domain_) return;
    double m = v;
    domain_->max_over_parts(std::span(&m, 1));
    what = domain_->first_text(v == m ? what : std::string());
    v = m;
  };
  const RowRange rows = owned_rows();
  StateReport r;
  r.step = step_;
  const std::size_t fastest = scan_grains(p_, setup_.box, r, rows);
  if (domain_) {
    // A failure stops the scan at its grain: the speeds are those of the grains before it in the
    // one-process order (this part's own up to it, the parts' before it).
    double first = r.failure ? -double(domain_->part()) : -double(domain_->parts());
    domain_->max_over_parts(std::span(&first, 1));
    if (-first < double(domain_->parts())) {
      double v = double(domain_->part()) <= -first ? r.max_speed : 0.0;
      domain_->max_over_parts(std::span(&v, 1));
      r.max_speed = v;
    }
  }
  first_of_parts(r.failure);
  if (r.failure) return r;
  std::string fastest_grain = rows.size() > 0 ? grain_at(p_, fastest) : std::string();
  most_of_parts(r.max_speed, fastest_grain);
  // Faster than any contact can stop short of the overlap limit: energy from nowhere.
  const TableI coeff = table_one(setup_.material);
  const double d = setup_.material.diameter;
  r.speed_limit = impact_speed_for_overlap(coeff.grain_grain, 0.5 * coeff.grain_mass,
                                           max_overlap_fraction * d, setup_.material.law);
  if (r.max_speed > r.speed_limit) {
    r.failure =
        fmt::format("step {}: {} moves at {:.3g} m/s, faster than {:.3g} m/s, the impact "
                    "speed at which a contact reaches the overlap limit ({:g} d): energy "
                    "from no physical source",
                    step_, fastest_grain, r.max_speed, r.speed_limit, max_overlap_fraction);
    return r;
  }
  deepest_contact(p_, setup_, list_.topo, r, rows);
  most_of_parts(r.peak_overlap, r.peak_contact);
  if (r.peak_overlap > max_overlap_fraction)
    r.failure = fmt::format("step {}: overlap {:.3g} of the smaller diameter {} (limit {:g}: the "
                            "grains are passing through each other, where no contact law holds)",
                            step_, r.peak_overlap, r.peak_contact, max_overlap_fraction);
  return r;
}

template <class Term> double Simulation::sum_over_grains(Term &&term) const {
  if (!domain_) return block_sum(p_.size(), term);
  std::vector<double> terms(owned_.size());
  for (std::size_t k = 0; k < terms.size(); ++k) terms[k] = term(owned_.begin + k);
  domain_->gather(terms);  // in part order: the one-process rows
  return block_sum(terms.size(), [&](std::size_t k) { return terms[k]; });
}

double Simulation::kinetic_energy() const {
  finish_kick();
  return sum_over_grains([&](std::size_t i) {
    return 0.5 * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]) /
           p_.inv_mass[i];
  });
}

double Simulation::rotational_energy() const {
  finish_kick();
  return sum_over_grains([&](std::size_t i) {
    return 0.5 * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]) /
           p_.inv_inertia[i];
  });
}

std::optional<std::size_t> Simulation::index_of_or_none(std::int64_t id) const {
  if (!index_valid_) {
    index_.clear();
    for (std::size_t i = 0; i < p_.size(); ++i) index_[p_.id[i]] = i;
    index_valid_ = true;
  }
  auto it = index_.find(id);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

std::size_t Simulation::index_of(std::int64_t id) const {
  if (auto i = index_of_or_none(id)) return *i;
  throw std::out_of_range("no particle with id " + std::to_string(id));
}

// Three springs of pair (a, b) with a as i, from `first` (kTangentialSpring or kRollingSpring).
std::optional<std::array<double, 3>> Simulation::pair_springs(std::int64_t a, std::int64_t b,
                                                              int first) const {
  const std::size_t ia = index_of(a), ib = index_of(b);
  const auto arrays = spring_arrays(list_.contacts);
  for (auto [row, other, swapped] : {std::tuple{ia, ib, false}, std::tuple{ib, ia, true}})
    for (std::uint32_t q = list_.topo.offset[row]; q < list_.topo.offset[row + 1]; ++q)
      if (list_.topo.j[q] == other) {
        std::array<double, 3> s;
        for (int v = 0; v < 3; ++v)
          s[v] = (swapped ? kSpringSign[first + v] : 1.0) * arrays[first + v][q];
        return s;
      }
  return std::nullopt;
}

std::optional<std::array<double, 3>> Simulation::pair_history(std::int64_t a,
                                                              std::int64_t b) const {
  return pair_springs(a, b, kTangentialSpring);
}
std::optional<std::array<double, 3>> Simulation::pair_rolling_history(std::int64_t a,
                                                                      std::int64_t b) const {
  return pair_springs(a, b, kRollingSpring);
}

std::array<double, 3> Simulation::body_history(std::size_t k, std::int64_t a) const {
  const std::size_t i = index_of(a);
  return {body_hist_.at(k).sx[i], body_hist_.at(k).sy[i], body_hist_.at(k).sz[i]};
}
std::array<double, 3> Simulation::body_rolling_history(std::size_t k, std::int64_t a) const {
  const std::size_t i = index_of(a);
  return {body_hist_.at(k).ux[i], body_hist_.at(k).uy[i], body_hist_.at(k).uz[i]};
}

} // namespace granlift
