// A box cut over 2, 3 and 4 ranks (parallel/slab_domain.hpp) steps its grains as the one-process
// run does, bit for bit: the bench bed, cut low so that it rebounds (grains cross the slabs'
// faces, the list is rebuilt, contacts open and close), and sheared by its bottom plane.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <fmt/format.h>

#include <gtest/gtest.h>
#include <mpi.h>

#include "granlift/core/record.hpp"
#include "granlift/neighbor/contact_history.hpp"
#include "granlift/parallel/slab_domain.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/bench_bed.hpp"

namespace granlift::parallel {
namespace {

// Every rank's own grains, gathered (Simulation::state) and put in id order.
Particles owned_in_id_order(const Simulation &sim) {
  Particles p = sim.state().particles;
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto c) { return p.id[a] < p.id[c]; });
  p.permute(order);
  return p;
}

Particles in_id_order(const Simulation &sim) {
  Particles p = sim.particles();
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto c) { return p.id[a] < p.id[c]; });
  p.permute(order);
  return p;
}

// "" when every field of every grain has the same bits; else how many grains differ, the first
// of them and its largest difference of position.
std::string difference(const Particles &a, const Particles &b) {
  if (a.id != b.id)
    return fmt::format("other grains: {} against {}", a.size(), b.size());
  std::size_t differ = 0, first = 0;
  double dx = 0;
  for (std::uint32_t i = 0; i < a.size(); ++i) {
    Bytes ra, rb;
    const std::uint32_t one[1] = {i};
    pack_rows(a, one, ra);
    pack_rows(b, one, rb);
    if (ra == rb)
      continue;
    if (differ++ == 0)
      first = i;
    dx = std::max({dx, std::abs(a.x[i] - b.x[i]), std::abs(a.y[i] - b.y[i]),
                   std::abs(a.z[i] - b.z[i])});
  }
  if (differ == 0)
    return "";
  std::string fields;
  for (auto [name, member] :
       {std::pair{"v", &Particles::vx}, {"v", &Particles::vy}, {"v", &Particles::vz},
        {"w", &Particles::wx}, {"w", &Particles::wy}, {"w", &Particles::wz},
        {"f", &Particles::fx}, {"f", &Particles::fy}, {"f", &Particles::fz},
        {"t", &Particles::tx}, {"t", &Particles::ty}, {"t", &Particles::tz}})
    if ((a.*member)[first] != (b.*member)[first])
      fields += fmt::format(" {} {:.17g}/{:.17g}", name, (a.*member)[first], (b.*member)[first]);
  return fmt::format("{} of {} grains differ (the first: id {} at x {:.5g} z {:.4g},{}), positions by up "
                     "to {:.3g} m",
                     differ, a.size(), a.id[first], a.x[first], a.z[first], fields, dx);
}

// The bench bed, read once.
const Particles &the_bed() {
  static const Particles bed = bench_bed(default_bench_bed_dir(), kBenchBedSeed, false);
  return bed;
}

// The bench bed cut at `cut` (so that it rebounds): on one process, and as this rank's part of
// a box over `comm`.
struct OneAndPart {
  SlabDomain domain;
  Simulation one, part;
  OneAndPart(const Comm &comm, double cut)
      : domain(comm), one(make_bed_benchmark(the_bed(), 1, 1, cut)),
        part(make_bed_benchmark(the_bed(), 1, 1, cut, &domain)) {}
  void run(std::int64_t steps) {
    one.run(steps);
    part.run(steps);
  }
};

TEST(DecomposedRun, StepsEveryGrainAsTheOneProcessRunBitForBit) {
  const Comm comm;
  OneAndPart runs(comm, 7e-3);  // about 2,000 grains
  Simulation &one = runs.one, &part = runs.part;
  const std::size_t n = one.particle_count();
  EXPECT_EQ(difference(owned_in_id_order(part), in_id_order(one)), "") << "at the start";
  for (int chunk = 0; chunk < 6; ++chunk) {
    runs.run(100);
    ASSERT_EQ(difference(owned_in_id_order(part), in_id_order(one)), "")
        << "after " << one.step_count() << " steps";
  }
  ASSERT_EQ(part.rebuilds(), one.rebuilds());
  EXPECT_GT(one.rebuilds(), 3);
  EXPECT_EQ(part.pair_contacts(), one.pair_contacts());
  EXPECT_GT(one.pair_contacts(), 100);  // the rebounding bed: about 650 at 600 steps
  // Most steps drifted inside the pair pass (the sent rows first), some before it.
  EXPECT_GT(part.fused_steps(), 300);
  EXPECT_LT(part.fused_steps(), part.step_count());
  // Grains crossed the faces between the slabs.
  const std::vector<double> moved =
      comm.sum_in_rank_order(std::vector<double>{double(runs.domain.halo().migrated)});
  if (comm.size() > 1)
    EXPECT_GT(moved[0], 0.0);
  EXPECT_EQ(comm.sum_in_rank_order(std::vector<double>{double(runs.domain.halo().owned)})[0],
            double(n));
  // The bottom plane's force and the energies: sums in row order over the grains, the ranks'
  // terms gathered, so bit for bit.
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(part.wall_force(0)[a], one.wall_force(0)[a]) << "axis " << a;
  EXPECT_GT(one.wall_contacts(0), 100);
  EXPECT_EQ(part.wall_contacts(0), one.wall_contacts(0));
  EXPECT_EQ(part.kinetic_energy(), one.kinetic_energy());
  EXPECT_EQ(part.rotational_energy(), one.rotational_energy());
}

TEST(DecomposedRun, ItsBlowUpChecksReportWhatTheOneProcessRunReports) {
  const Comm comm;
  OneAndPart runs(comm, 7e-3);
  Simulation &one = runs.one, &part = runs.part;
  runs.run(50);
  const auto same = [](const StateReport &a, const StateReport &b) {
    EXPECT_EQ(a.failure, b.failure);
    EXPECT_EQ(a.peak_overlap, b.peak_overlap);
    EXPECT_EQ(a.peak_contact, b.peak_contact);
    EXPECT_EQ(a.max_speed, b.max_speed);
  };
  same(part.inspect(0.1), one.inspect(0.1));
  // A grain whose speed is no longer finite, and one too fast: found wherever it is.
  for (Simulation *s : {&one, &part}) {
    Particles &p = s->edit_particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.id[i] == 1500)
        p.vx[i] = 400.0;
      if (p.id[i] == 900)
        p.vy[i] = std::nan("");
    }
  }
  const StateReport a = one.inspect(0.1), b = part.inspect(0.1);
  ASSERT_TRUE(a.failure);
  EXPECT_NE(a.failure->find("grain 900"), std::string::npos) << *a.failure;
  same(b, a);
}

TEST(DecomposedRun, KeepsItsBitsOnMoreThreadsPerRank) {
  const Comm comm;
  const Particles &bed = the_bed();
  constexpr double kCut = 5e-3;
  Simulation one = make_bed_benchmark(bed, 1, 1, kCut);
  one.run(200);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(3);
  SlabDomain domain(comm);
  Simulation part = make_bed_benchmark(bed, 1, 1, kCut, &domain);
  part.run(200);
  omp_set_num_threads(threads);
  EXPECT_EQ(difference(owned_in_id_order(part), in_id_order(one)), "");
}

// A pair list's springs by id pair.
std::vector<HistoryEntry> springs_of(const SimulationState &s) {
  return save_history(s.pairs, s.particles.id.data());
}

bool same_springs(const std::vector<HistoryEntry> &a, const std::vector<HistoryEntry> &b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](const HistoryEntry &x, const HistoryEntry &y) {
           return x.key == y.key && std::equal(std::begin(x.s), std::end(x.s), std::begin(y.s));
         });
}

TEST(DecomposedRun, ItsStateIsTheOneProcessStateAndResumesOnAnyRankCount) {
  const Comm world;
  OneAndPart runs(world, 7e-3);
  Simulation &one = runs.one, &part = runs.part;
  runs.run(300);
  // The gathered state is the one-process state: rows, reference positions, body histories,
  // the pair list and its springs (the per-pair forces of the last step are not state).
  const SimulationState a = one.state(), b = part.state();
  EXPECT_EQ(b.step, a.step);
  EXPECT_EQ(b.rebuilds, a.rebuilds);
  EXPECT_EQ(b.pair_contacts, a.pair_contacts);
  EXPECT_EQ(difference(b.particles, a.particles), "");
  EXPECT_EQ(b.particles.id, a.particles.id) << "the rows in the one-process order";
  EXPECT_TRUE(b.ref_x == a.ref_x && b.ref_y == a.ref_y && b.ref_z == a.ref_z);
  ASSERT_EQ(b.body_history.size(), a.body_history.size());
  for (std::size_t k = 0; k < a.body_history.size(); ++k)
    EXPECT_TRUE(b.body_history[k].sx == a.body_history[k].sx &&
                b.body_history[k].sz == a.body_history[k].sz &&
                b.body_history[k].fz == a.body_history[k].fz)
        << "body " << k;
  EXPECT_EQ(b.pairs.topo.i, a.pairs.topo.i);
  EXPECT_EQ(b.pairs.topo.j, a.pairs.topo.j);
  EXPECT_EQ(b.pairs.topo.image, a.pairs.topo.image);
  EXPECT_TRUE(same_springs(springs_of(b), springs_of(a)));
  one.run(300);
  // Resumed on 1 to all of the ranks (the first m of them), and on one process without a
  // domain: each continues as the uninterrupted run.
  for (int m = 1; m <= world.size(); ++m) {
    MPI_Comm sub = MPI_COMM_NULL;
    MPI_Comm_split(MPI_COMM_WORLD, world.rank() < m ? 0 : MPI_UNDEFINED, world.rank(), &sub);
    if (sub != MPI_COMM_NULL) {
      const Comm c(sub);
      SlabDomain d(c);
      Simulation resumed(one.setup(), b, &d);
      resumed.run(300);
      EXPECT_EQ(difference(owned_in_id_order(resumed), in_id_order(one)), "")
          << "resumed on " << m << " ranks";
      MPI_Comm_free(&sub);
    }
    world.barrier();
  }
  Simulation alone(one.setup(), b);
  alone.run(300);
  EXPECT_EQ(difference(in_id_order(alone), in_id_order(one)), "") << "resumed on one process";
}

TEST(DecomposedRun, AddsAndRemovesGrainsAsTheOneProcessRunDoes) {
  const Comm comm;
  const Particles &bed = the_bed();
  constexpr double kCut = 5e-3;
  OneAndPart runs(comm, kCut);
  Simulation &one = runs.one, &part = runs.part;
  const auto both = [&](auto &&change) {
    change(one);
    change(part);
  };
  const std::int64_t n0 = std::int64_t(one.particle_count());  // ids 1 .. n0
  both([](Simulation &s) { s.run(100); });
  // A layer poured on top: the bed's grains from 5 to 6.5 mm, 1.5 mm higher, falling.
  Particles layer;
  for (std::size_t i = 0; i < bed.size(); ++i)
    if (bed.z[i] >= kCut && bed.z[i] < kCut + 1.5e-3) {
      const double pos[3] = {bed.x[i], bed.y[i], bed.z[i] + 1.5e-3}, vel[3] = {0, 0, -0.05},
                   w[3] = {0, 0, 0};
      layer.push_back(std::int64_t(1000000 + i), pos, vel, w, 2.0 * bed.radius[i], bed.density[i]);
    }
  ASSERT_GT(layer.size(), 300u);
  both([&](Simulation &s) { s.add_particles(layer); });
  both([](Simulation &s) { s.run(150); });
  // Every seventh grain of the bed taken away, wherever it is.
  std::vector<std::int64_t> gone;
  for (std::int64_t id = 7; id <= n0; id += 7)
    gone.push_back(id);
  both([&](Simulation &s) { s.remove_particles(gone); });
  both([](Simulation &s) { s.run(150); });
  EXPECT_EQ(difference(owned_in_id_order(part), in_id_order(one)), "");
  EXPECT_EQ(part.rebuilds(), one.rebuilds());
  // An id that is nowhere is refused on every rank alike.
  EXPECT_THROW(part.remove_particles({99999999}), std::out_of_range);
}

} // namespace
} // namespace granlift::parallel
