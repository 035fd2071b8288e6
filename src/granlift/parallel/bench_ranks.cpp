#include "granlift/parallel/bench_ranks.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>

#include <fmt/format.h>

#include "granlift/io/particle_csv.hpp"
#include "granlift/parallel/comm.hpp"
#include "granlift/parallel/slab_domain.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/perf/machine.hpp"

namespace granlift::parallel {

namespace {

// The largest and the mean over the ranks of `v`.
struct Spread {
  double max = 0, mean = 0;
};
Spread spread(const Comm &comm, double v) {
  Spread s;
  for (const Bytes &b : comm.all_gather(std::span(reinterpret_cast<const std::byte *>(&v),
                                                  sizeof v))) {
    double x = 0;
    std::memcpy(&x, b.data(), sizeof x);
    s.max = std::max(s.max, x);
    s.mean += x / comm.size();
  }
  return s;
}

int run_bench(const BenchOptions &opt) {
  const Comm comm;
  const Particles bed = bench_bed_of(opt, comm.rank() == 0);
  SlabDomain domain(comm);
  Simulation sim = make_bed_benchmark(bed, opt.tiles_x, 1, kBenchBoxZ, &domain);
  set_rolling_friction(sim, opt.rolling_friction);
  const std::size_t particles = bed.size() * std::size_t(opt.tiles_x);
  const std::int64_t rebuilds0 = sim.rebuilds();
  comm.barrier();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(opt.steps);
  comm.barrier();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const HaloCounts &h = domain.halo();
  const Spread ghosts = spread(comm, double(h.ghosts)), owned = spread(comm, double(h.owned));
  const Spread update = spread(comm, h.update_s), rebuild = spread(comm, h.rebuild_s);
  const Spread memory = spread(comm, rss_bytes() / double(std::max<std::size_t>(h.owned, 1)));
  Particles all;
  if (!opt.final_state.empty())
    all = sim.state().particles;  // the one-rank rows (collective)
  if (comm.rank() != 0)
    return 0;
  const double rate = double(particles) * double(opt.steps) / wall;
  fmt::print("particles              {}\n", particles);
  fmt::print("steps                  {}\n", opt.steps);
  fmt::print("ranks                  {}\n", comm.size());
  fmt::print("threads per rank       {}\n", omp_get_max_threads());
  fmt::print("wall seconds           {:.3f}\n", wall);
  fmt::print("particle-steps per s   {:.4g}\n", rate);
  fmt::print("neighbour rebuilds     {}\n", sim.rebuilds() - rebuilds0);
  fmt::print("grains per rank        {:.0f} (most {:.0f})\n", owned.mean, owned.max);
  fmt::print("ghosts per rank        {:.0f} (most {:.0f}; {:.0f} bytes a step each way)\n",
             ghosts.mean, ghosts.max, ghosts.mean * 9 * sizeof(double));
  fmt::print("ghost updates          {:.1f} % of the wall time (most {:.1f} %)\n",
             100.0 * update.mean / wall, 100.0 * update.max / wall);
  fmt::print("migration + ghosts     {:.1f} % of the wall time at rebuilds\n",
             100.0 * rebuild.mean / wall);
  fmt::print("memory per grain       {:.0f} bytes resident per own grain (most {:.0f})\n",
             memory.mean, memory.max);
  if (opt.profile) {
    const StageTimes &t = sim.stage_times();
    fmt::print("rank 0's time (s): pair forces {:.3f}, walls+gravity {:.3f}, integration {:.3f} "
               "(ghost updates {:.3f} of it), list build+sort {:.3f} (migration and ghosts {:.3f} "
               "of it)\n",
               t.pair_forces, t.bodies, t.integrate, h.update_s, t.rebuild, h.rebuild_s);
  }
  if (!opt.final_state.empty())
    write_particle_csv(opt.final_state, all);
  return 0;
}

} // namespace

int bench_on_ranks(const BenchOptions &opt) {
  try {
    return run_bench(opt);
  } catch (const std::exception &e) {
    // The other ranks wait in a collective: end them all.
    std::fprintf(stderr, "granlift: failed on rank %d: %s\n", Comm().rank(), e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
    return 1;
  }
}

} // namespace granlift::parallel
