#include "granlift/perf/bench_command.hpp"

#include <omp.h>

#include <fstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granlift/forces/contact_forces.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/perf/bench_bed.hpp"
#include "granlift/perf/bench_scale.hpp"
#include "granlift/perf/machine.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

namespace {

nlohmann::json result_json(const BenchResult &r, const BenchOptions &opt) {
  return {{"benchmark", "bench-bed"},
          {"rolling_friction", opt.rolling_friction},
          {"size_std", opt.size_std},
          {"particles", r.particles},
          {"steps", opt.steps},
          {"threads", omp_get_max_threads()},
          {"wall_s", r.wall_s},
          {"particle_steps_per_s", r.particle_steps_per_s},
          {"contacts_per_particle", r.contacts_per_particle},
          {"rebuilds", r.rebuilds},
          {"avx512_pair_kernel", pair_forces_use_avx512()},
          {"peak_rss_bytes", peak_rss_bytes()},
          {"machine", machine_description()}};
}

void print_result(const BenchResult &r, std::int64_t steps) {
  fmt::print("particles              {}\n", r.particles);
  fmt::print("steps                  {}\n", steps);
  fmt::print("threads                {}\n", omp_get_max_threads());
  fmt::print("wall seconds           {:.3f}\n", r.wall_s);
  fmt::print("particle-steps per s   {:.4g}\n", r.particle_steps_per_s);
  fmt::print("contacts per particle  {:.3f}\n", r.contacts_per_particle);
  fmt::print("neighbour rebuilds     {}\n", r.rebuilds);
  fmt::print("pair kernel            {}\n", pair_forces_use_avx512() ? "AVX-512" : "baseline");
}

// The time of each stage, printed and added to the record.
void print_profile(const StageTimes &t, nlohmann::json &j) {
  const double total = t.pair_forces + t.bodies + t.integrate + t.rebuild;
  fmt::print("time breakdown (s, share of stepping):\n");
  for (auto [name, v] : {std::pair{"pair forces", t.pair_forces},
                         {"walls+gravity", t.bodies},
                         {"integration", t.integrate},
                         {"list build+sort", t.rebuild}})
    fmt::print("  {:<18} {:8.3f}  {:5.1f} %\n", name, v, 100.0 * v / total);
  j["profile_s"] = {{"pair_forces", t.pair_forces},
                    {"bodies", t.bodies},
                    {"integrate", t.integrate},
                    {"rebuild", t.rebuild}};
}

void append_record(const nlohmann::json &j, const std::filesystem::path &results) {
  std::ofstream f(results, std::ios::app);
  f << j.dump() << "\n";
  if (!f)
    throw std::runtime_error("cannot append to " + results.string());
  fmt::print("recorded in {}\n", results.string());
}

} // namespace

Particles bench_bed_of(const BenchOptions &opt, bool verbose) {
  return opt.state.empty()
             ? bench_bed(default_bench_bed_dir(), kBenchBedSeed, verbose, false, opt.size_std)
             : read_particle_csv(opt.state);
}

int bench_command(const BenchOptions &opt, const std::filesystem::path &results) {
  const Particles bed = bench_bed_of(opt, true);
  if (opt.scale)
    return bench_scale(bed, opt.steps, opt.rounds, opt.profile);
  Simulation sim = make_bed_benchmark(bed, opt.tiles_x);
  set_rolling_friction(sim, opt.rolling_friction);
  const BenchResult r = run_benchmark(sim, opt.steps);
  if (!opt.final_state.empty())
    write_particle_csv(opt.final_state, sim.particles());
  nlohmann::json j = result_json(r, opt);
  print_result(r, opt.steps);
  if (opt.profile)
    print_profile(sim.stage_times(), j);
  if (opt.record)
    append_record(j, results);
  return 0;
}

int bench_bed_command(std::uint64_t seed, const std::string &out, bool remake,
                      double size_std) {
  const Particles bed = bench_bed(default_bench_bed_dir(), seed, true, remake, size_std);
  const BenchResult r = [&] {
    Simulation sim = make_bed_benchmark(bed);
    return run_benchmark(sim, 1);
  }();
  fmt::print("bench bed              {}\n",
             bench_bed_file(default_bench_bed_dir(), seed, size_std).string());
  fmt::print("particles              {}\n", bed.size());
  fmt::print("contacts per particle  {:.3f}\n", r.contacts_per_particle);
  if (!out.empty()) {
    write_particle_csv(out, bed);
    fmt::print("written to             {}\n", out);
  }
  return 0;
}

} // namespace granlift
