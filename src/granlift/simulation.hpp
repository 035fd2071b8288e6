#pragma once
// The Simulation owns the particle data, the pair list with its history and the rigid bodies,
// and fixes the order of the stages of a step (ARCHITECTURE.md). The stages themselves are
// free functions (neighbor/, forces/, integrate/).
#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "granlift/core/box.hpp"
#include "granlift/core/material.hpp"
#include "granlift/core/particles.hpp"
#include "granlift/domain.hpp"
#include "granlift/forces/coefficients.hpp"
#include "granlift/forces/contact_forces.hpp"
#include "granlift/geometry/obstacles.hpp"
#include "granlift/integrate/verlet.hpp"
#include "granlift/neighbor/cell_list.hpp"
#include "granlift/neighbor/contact_history.hpp"
#include "granlift/neighbor/pair_list.hpp"

namespace granlift {

struct SimulationSetup {
  Box box;
  Material material;
  double dt = 1e-5;                           // [s]
  std::array<double, 3> gravity{0, 0, -kGravity}; // [m/s^2], applied to groups with gravity on
  double skin = 0;                            // Verlet skin [m]; 0 means 0.1 d
  std::vector<Group> groups{Group{}};         // group 0: free grains with gravity
  std::vector<PlaneWall> walls;
  std::optional<Cylinder> cylinder;
  bool spatial_sort = true;  // reorder particles by cell at every rebuild
  // The largest grain radius the run will hold [m] (0: the largest present at each change):
  // the cell grid is sized for it from the start. A run on ranks must keep one grid, and a
  // polydisperse pour adds larger grains as it goes.
  double largest_radius = 0;
};

// Everything a bitwise restart needs. What the stages derive (cell grid, species table, id
// index) is rebuilt from it; the pair list is restored as it was, never rebuilt, since a
// rebuild at another step changes the summation order (ARCHITECTURE.md "Determinism").
struct SimulationState {
  std::int64_t step = 0, rebuilds = 0, pair_contacts = 0;
  std::vector<Group> groups;
  std::vector<PlaneWall> walls;
  std::optional<Cylinder> cylinder;
  Particles particles;
  std::vector<BodyHistory> body_history; // walls first, then the cylinder
  BodyForces body_forces;                // of the last step
  PairList pairs;
  std::vector<double> ref_x, ref_y, ref_z; // positions at the last rebuild (skin test)
};

// Simulation::inspect's findings.
struct StateReport {
  std::int64_t step = 0;
  std::optional<std::string> failure; // no longer physics: "step N: what, which grain, where"
  double peak_overlap = 0;            // deepest contact over the smaller diameter (0: none)
  std::string peak_contact;           // "between grain 7 at (...) and grain 9 at (...)", ...
  double max_speed = 0;               // fastest grain [m/s]
  double speed_limit = 0;             // impact speed reaching the overlap limit [m/s]
};

// Wall-clock seconds spent in each stage since construction.
struct StageTimes {
  double pair_forces = 0;  // contact law over the pair list, added to both grains
  double bodies = 0;       // walls, cylinder and gravity
  double integrate = 0, rebuild = 0;
};

class Simulation {
public:
  // Throws std::invalid_argument for ids outside [0, 2^32), an unknown group index, more
  // rigid bodies than kMaxBodies, or a box too small for the cell list.
  //
  // With a `domain` (domain.hpp; it must outlive the Simulation) this is one part of a box cut
  // over several processes: every part is given every grain, keeps its own and its ghosts, and
  // steps its own (owned_rows()). Every part must then make the same calls in the same order
  // (each step and look that sums over the parts is collective). The grains' trajectories are
  // the one-process run's, bit for bit; changes of the particle set and edits are made on every
  // part alike (add_particles given the same grains everywhere). Not yet on several parts: body
  // totals in the one-process run's bits (they agree to round-off).
  Simulation(SimulationSetup setup, Particles particles, Domain *domain = nullptr);

  // Continue exactly from `state` (from state() of a simulation with the same setup: box,
  // material, dt, gravity, skin, sort flag; the groups, walls and cylinder come from the
  // state). Throws std::invalid_argument if the arrays do not fit together. With a `domain`,
  // this part of it (every part given the same state), whatever number of parts made it.
  Simulation(SimulationSetup setup, SimulationState state, Domain *domain = nullptr);

  void step();
  void run(std::int64_t steps);

  // A copy of the whole dynamic state (for a checkpoint). On a part of a decomposed box, the
  // whole box's, gathered from every part (collective): the one-process run's state, but for
  // the pair forces of its last step (not kept in a state).
  SimulationState state() const;

  // The state at the end of the last step. A step leaves its closing half-kick pending (the
  // next step does it in the same pass as its opening one); every accessor of the state does
  // it first (finish_kick), so what they return is the full-step state, and the trajectory is the
  // same whenever that happens.
  const Particles &particles() const {
    finish_kick();
    return p_;
  }
  std::size_t particle_count() const { return p_.size(); } // without finishing the kick
  // Every grain of the box in the one-process run's rows: particles() without a domain; on a
  // part, every part's own rows gathered (collective: a copy, made anew at each call). For the
  // looks of a protocol that read the whole box (levels, pouring, the lid, outputs).
  const Particles &all_particles() const;
  // The grains in the whole box: particle_count() without a domain; on a part, the parts' own
  // grains together (counted at each change of the particle set and rebuild).
  std::size_t box_grain_count() const { return domain_ ? box_grains_ : p_.size(); }
  // The part of a decomposed box that this simulation steps; none for the whole box.
  const Domain *domain() const { return domain_; }
  // The rows of particles() that are this part's own grains (all of them without a domain);
  // the others are ghosts, whose velocities and forces between steps are not theirs.
  OwnedRows owned_rows() const { return domain_ ? owned_ : OwnedRows{0, p_.size()}; }
  // The grains' positions and radii, without finishing the kick (the pending half-kick changes only
  // velocities and forces): for samplers that need no more, so that their looks cost nothing.
  struct Positions {
    const std::vector<double> &x, &y, &z, &radius;
  };
  Positions positions() const { return {p_.x, p_.y, p_.z, p_.radius}; }
  const SimulationSetup &setup() const { return setup_; }
  // Groups may be changed between steps (switch gravity off, set the drive velocity). Call it
  // anew for each change: a reference kept across steps bypasses finish_kick, and both the
  // pending half-kick and step()'s bound on the drift (imposed velocities unchanged since the
  // last drift) assume the groups of their step.
  std::vector<Group> &groups() {
    before_change();  // the pending kick uses the groups of its step
    return setup_.groups;
  }
  // Wall velocities may be changed between steps (start the drive).
  std::vector<PlaneWall> &walls() { return setup_.walls; }
  // The grains' material from the next step on (grain-grain and grain-body; a preparation may
  // pour with another friction and rolling friction and restore the material's). The springs
  // keep their values; the next step's caps apply the new coefficients to them. The time step
  // is the caller's to keep valid for it.
  void set_material(const Material &m);

  std::int64_t step_count() const { return step_; }
  double time() const { return step_ * setup_.dt; }
  std::int64_t rebuilds() const { return rebuilds_; }
  std::size_t pair_count() const { return list_.size(); }
  // Grain-grain pairs in contact at the last force computation. On a part of a decomposed box,
  // collective: the whole box's count (each pair counted by the part owning its row's grain).
  std::int64_t pair_contacts() const;
  const StageTimes &stage_times() const { return times_; }

  // Force the grains exert on wall k / on the cylinder, and their contact counts, this step.
  // A force is the sum over the grains in contact in row order (from the body histories, once
  // per step): the same bits on any thread count and, on a part of a decomposed box
  // (collective), the one-process run's.
  std::array<double, 3> wall_force(std::size_t k) const { return body_totals().force[k]; }
  std::array<double, 3> cylinder_force() const;
  std::int64_t wall_contacts(std::size_t k) const { return body_forces_.contacts[k]; }
  std::int64_t cylinder_contacts() const;

  // What a blow-up check (run_control.hpp) measures of the state: a failure when it is no
  // longer physics (a non-finite position, velocity, spin or force; a centre outside the box
  // along z, i.e. through a wall; a grain faster than the impact speed at which a contact of
  // the default grain would reach max_overlap_fraction d, i.e. energy without a source; an
  // overlap above max_overlap_fraction of the smaller diameter, grain-grain, or of the grain's
  // diameter, grain-body), with the step and the ids and positions of the offender; the
  // deepest contact and the fastest grain either way. O(particles + pairs). On a part of a
  // decomposed box, collective: the whole box's report (the one-process run's).
  StateReport inspect(double max_overlap_fraction) const;

  // Sums over the grains in fixed blocks of rows, the same bits on any thread count and, on a
  // part of a decomposed box (collective), the one-process run's.
  double kinetic_energy() const;     // sum of m v^2 / 2 [J]
  double rotational_energy() const;  // sum of I w^2 / 2 [J]

  // Current array index of a global id (the store is re-sorted; do not keep indices).
  std::size_t index_of(std::int64_t id) const;
  // Tangential spring of grain a relative to grain b, if the pair is in the list.
  std::optional<std::array<double, 3>> pair_history(std::int64_t a, std::int64_t b) const;
  // Tangential spring of grain a against body k (walls first, then the cylinder).
  std::array<double, 3> body_history(std::size_t k, std::int64_t a) const;
  // The rolling springs (material.rolling_friction; the same seen from either grain).
  std::optional<std::array<double, 3>> pair_rolling_history(std::int64_t a, std::int64_t b) const;
  std::array<double, 3> body_rolling_history(std::size_t k, std::int64_t a) const;

  // Rebuild the pair list (and re-sort, if enabled) now, carrying the history over (for the
  // same grains in the same rows as the last build: after edits, particles_changed()).
  void rebuild();

  // Changing the particle set between steps (the study's pouring, cylinder insertion, lid).
  // Histories of the remaining contacts are kept; forces are recomputed for the new state.
  void add_particles(const Particles &more);  // ids must be new
  void remove_particles(const std::vector<std::int64_t> &ids);
  void set_cylinder(std::optional<Cylinder> cylinder);
  // Direct access for edits of velocities, groups, positions, sizes (not the number of
  // grains); call particles_changed() afterwards (it re-derives species and cells, rebuilds
  // carrying the springs by id pair, and recomputes forces).
  Particles &edit_particles() {
    before_change();
    return p_;
  }
  void particles_changed();

  // Whether the steps keep each pair's force for for_each_pair_contact (on by default). A run
  // that measures only some steps switches it off and on again before each measured step:
  // storing them costs about a tenth of the step.
  void keep_pair_forces(bool on) { scratch_.keep_pair_forces = on; }

  // Whether a step may drift its grains inside the pair pass when the list is certain to stay
  // valid (on by default; step()). Either way the trajectory has the same bits: for tests and
  // benchmarks.
  void fuse_drift(bool on) { fuse_drift_ = on; }
  // How often a drifting step inside the pair pass measures the displacements from the list's
  // reference positions (at least every `steps` steps, and every step once the bound nears the
  // skin; 8 by default). Steps in between trust the bound (step()); the trajectory has the same
  // bits for any value: for tests and benchmarks.
  void measure_drift_every(int steps) { measure_every_ = std::max(1, steps); }
  // Steps so far that drifted inside the pair pass.
  std::int64_t fused_steps() const { return fused_steps_; }

  // Throws std::logic_error if this step did not keep its pair forces (keep_pair_forces).
  void require_pair_forces() const {
    if (pair_forces_step_ != step_)
      throw std::logic_error("the pair forces of step " + std::to_string(step_) +
                             " were not kept (Simulation::keep_pair_forces)");
  }
  // Every grain-grain pair in contact this step: visit(i, j, branch, force) with the array
  // indices, branch = x_i - x_j (periodic image applied) and the force on i [N], in row order
  // and each row's pairs in list order. Throws as require_pair_forces() if this step did not
  // keep them. On a part of a decomposed box, the pairs listed in its own rows: over the parts,
  // in part order, the one-process run's pairs in its order, each once.
  template <class Visit> void for_each_pair_contact(Visit &&visit) const {
    require_pair_forces();
    const OwnedRows own = owned_rows();
    for (std::size_t i = own.begin; i < own.end; ++i)
      for (std::uint32_t q = list_.topo.offset[i]; q < list_.topo.offset[i + 1]; ++q) {
        if (list_.contacts.fx[q] == 0.0 && list_.contacts.fy[q] == 0.0 &&
            list_.contacts.fz[q] == 0.0)
          continue;
        const std::uint32_t j = list_.topo.j[q];
        const double branch[3] = {p_.x[i] - p_.x[j] + list_.topo.shift_x[list_.topo.image[q]],
                                  p_.y[i] - p_.y[j] + list_.topo.shift_y[list_.topo.image[q]],
                                  p_.z[i] - p_.z[j]};
        const double force[3] = {list_.contacts.fx[q], list_.contacts.fy[q], list_.contacts.fz[q]};
        visit(i, std::size_t(j), branch, force);
      }
  }
  // Every grain in contact with body k (walls first, then the cylinder) this step, in row
  // order: visit(i, force of the body on the grain [N]). On a part, its own grains.
  template <class Visit> void for_each_body_contact(std::size_t k, Visit &&visit) const {
    const BodyHistory &h = body_hist_.at(k);
    const OwnedRows own = owned_rows();
    for (std::size_t i = own.begin; i < own.end; ++i)
      if (h.fx[i] != 0.0 || h.fy[i] != 0.0 || h.fz[i] != 0.0) {
        const double force[3] = {h.fx[i], h.fy[i], h.fz[i]};
        visit(i, force);
      }
  }
  // Body index of the cylinder for for_each_body_contact (walls come first).
  std::size_t cylinder_body() const { return setup_.walls.size(); }

private:
  // Rebuild the list after a change of the particle set, its springs found by id from `saved`.
  void rebuild_with(const std::vector<HistoryEntry> &saved);
  std::optional<std::array<double, 3>> pair_springs(std::int64_t a, std::int64_t b,
                                                    int first) const;
  // Rebuild the list for the same grains (the skin test, rebuild()), keeping their springs.
  void rebuild_same_grains();
  // Whether the pair list (if built) has a row for each grain: not so after an edit that
  // changed the number of grains (refused) or before the first build (no list, no springs).
  bool list_rows_are_grains() const {
    return list_.topo.offset.empty() || list_.topo.offset.size() == p_.size() + 1;
  }
  // Wrap, sort and list the grains (the rebuilds' common part; springs zero): returns the new
  // row of each old row.
  std::vector<std::uint32_t> sort_and_list();
  // sort_and_list's parts: wrap and sort (returning the new row of each old row), then list the
  // pairs with a grain in `rows` and take the reference positions.
  std::vector<std::uint32_t> sort_grains();
  void list_grains(RowRange rows = {});
  void check_particles(const Particles &p) const;
  void refresh_particle_kinds();
  // The sum of term(i) over the box's grains in fixed blocks of rows (on a part, its own rows'
  // terms gathered first: the one-process run's sum).
  template <class Term> double sum_over_grains(Term &&term) const;
  // The cell grid for grains of radius up to `largest_radius` (and the default grain's; on a
  // part, the largest over the parts: one grid for all).
  void size_grid(double largest_radius);
  std::optional<std::size_t> index_of_or_none(std::int64_t id) const;
  // Forces of the current positions. In a step (`advance_history`) the springs advance by dt;
  // with `drift` the pair pass first kicks and drifts each block's grains (see step()), and with
  // `measure` also measures their displacements since the list's build (block_drift_).
  void compute_forces(bool advance_history, bool drift = false, bool measure = true);
  template <class F> void with_coefficients(F &&f);
  // The pair pass's per-block work (compute_forces): before a block's pairs, its grains' drift
  // (with `drift`) and body forces and gravity (thread 0 adds its time in each to `spent`:
  // [drift, bodies]); once its pairs are in, its largest acceleration.
  template <class Coef>
  void start_block(const Coef &coef, double history_dt, bool drift, bool measure, std::size_t i0,
                   std::size_t i1, std::size_t block, double spent[2]);
  void finish_block(std::size_t i0, std::size_t i1, std::size_t block);

  // The rebuild of a part of a decomposed box: its grains redistributed over the parts, sorted,
  // listed, their springs from their owners. `own`: the rows of its own grains that remain (by
  // default all of them), `added`: the grains added to the box (the same on every part).
  void rebuild_part(const std::vector<std::uint32_t> *own = nullptr, const Particles &added = {});
  // remove_particles on a part: its own grains that remain, redistributed.
  void remove_on_part(const std::vector<std::int64_t> &ids);
  // The opening half of a step on this part's own grains (the pending closing half-kick with
  // it), then the ghosts from their owners; the displacement test's numbers over all parts.
  DriftStats drift_part();
  // The opening half of a step for rows [i0, i1) (with the pending closing half-kick if any):
  // kick and drift, measuring the displacements from the reference positions with `measure`.
  DriftStats drift_rows(std::size_t i0, std::size_t i1, bool measure);
  // In a step that drifts inside the pair pass: the same for the own grains that other parts
  // hold as ghosts, first (their new positions must reach those parts before the pass), then
  // the ghosts from their owners. The pass drifts the interior rows.
  void drift_sent_rows(bool measure);
  // The skin test's numbers of this step (drift and acceleration), the largest over the parts.
  void motion_over_parts();
  // Keep rows `rows` of the grains, their body histories and (with `refs`) the reference
  // positions.
  void keep_rows(const std::vector<std::uint32_t> &rows, bool refs);
  // A part's share of a whole box's state (the constructor from a state): its rows, the cells
  // and list of the state's last rebuild (from its reference positions), the springs by id.
  void deal_out_state();
  // state() on a part: `s`, this part's, made the whole box's, gathered.
  void gather_state(SimulationState &s) const;

  SimulationSetup setup_;
  Domain *domain_ = nullptr;
  OwnedRows owned_;
  RowRange interior_;           // of owned_, the rows no other part holds as ghosts
  DriftStats sent_drift_;       // drift_sent_rows' numbers
  std::size_t box_grains_ = 0;  // box_grain_count() on a part
  mutable Particles all_;       // all_particles() on a part
  // On a part, after its rows were settled: owned_, interior_ and box_grains_ (collective).
  void take_part_rows(const PartRows &rows);
  bool distributed_ = false;  // whether the grains have been redistributed once
  // The closing half-kick of the last step, if not done yet (see particles()).
  void finish_kick() const;
  // Before a change of the grains, groups or bodies: finish_kick, and let the next step not trust
  // the last drift's bound (step()).
  void before_change() {
    finish_kick();
    fusable_ = false;
  }

  mutable Particles p_; // mutable: finish_kick() completes a pending kick in const accessors
  mutable bool kick_pending_ = false;
  // Whether the last step's drift and forces bound the next drift (step()): false before the
  // first step and after any change of the grains, groups or bodies; a look keeps it.
  bool fusable_ = false;
  Bodies bodies_;
  std::vector<BodyHistory> body_hist_;
  SpeciesTable species_;
  CellGrid grid_;
  CellList cells_;
  PairList list_;
  std::vector<double> ref_x_, ref_y_, ref_z_;
  mutable std::unordered_map<std::int64_t, std::size_t> index_;
  mutable bool index_valid_ = false;
  // The bodies' contact counts of the last force computation, and their forces once summed
  // (body_totals).
  mutable BodyForces body_forces_;
  mutable bool forces_summed_ = false;
  const BodyForces &body_totals() const;
  std::vector<BodyForces> block_forces_;  // body contact counts per block of the pair list
  // The last step's motion, for the next one's skin test (step()): its largest squared
  // displacement since the list was built (if measured) and squared drift speed, and the
  // largest squared acceleration |F|/m of its forces; per block of the list while the pass
  // runs. moved_bound_: an upper bound on the largest displacement since the list was built,
  // exact in a step that measured it; unmeasured_: steps since one did.
  DriftStats last_drift_;
  double last_accel2_ = 0, moved_bound_ = 0;
  int unmeasured_ = 0, measure_every_ = 8;
  std::vector<DriftStats> block_drift_;
  std::vector<double> block_accel2_;
  bool fuse_drift_ = true;
  std::int64_t fused_steps_ = 0;
  ForceScratch scratch_;                  // of the force stages
  std::int64_t step_ = 0, rebuilds_ = 0, pair_contacts_ = 0;
  std::int64_t pair_forces_step_ = -1;  // the step whose pair forces the list holds
  double max_radius_ = 0;
  StageTimes times_;
};

} // namespace granlift
