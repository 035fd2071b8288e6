#include "granlift/perf/bench_bed.hpp"

#include <system_error>

#include <fmt/format.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/io/errors.hpp"
#include "granlift/io/particle_csv.hpp"
#include "granlift/perf/bed_benchmark.hpp"
#include "granlift/study/protocol.hpp"

namespace granlift {

namespace fs = std::filesystem;

namespace {

// The study's defaults (material, dt, pouring and settling) in the benchmark box.
StudyConfig bench_bed_config(std::uint64_t seed, double size_std) {
  StudyConfig cfg;
  cfg.study.mode = StudyMode::free_surface;
  cfg.study.seed = seed;
  if (size_std > 0) {
    cfg.study.size_distribution = SizeLaw::truncated_normal;
    cfg.study.size_std = size_std;
  }
  const double d = cfg.material.diameter;
  cfg.study.box_d = {kBenchBoxX / d, kBenchBoxY / d, kBenchBoxZ / d};
  cfg.neighbor.skin = 0.1 * d;
  return cfg;
}

// The benchmark box with the flat bottom plane of the study's set-up (its safety floor at z = 0)
// as the only floor: no bottom layer of spheres.
study::StudyGeometry bench_bed_geometry(const StudyConfig &cfg) {
  study::StudyGeometry geo;
  geo.d = cfg.material.diameter;
  geo.Lx = kBenchBoxX, geo.Ly = kBenchBoxY, geo.Lz = kBenchBoxZ;
  geo.box.hi[0] = geo.Lx, geo.box.hi[1] = geo.Ly, geo.box.hi[2] = geo.Lz;
  geo.floor = 0.0;
  geo.target_surface = kBenchBedSurfaceD * geo.d;
  return geo;
}

} // namespace

Particles make_bench_bed(std::uint64_t seed, bool verbose, double size_std) {
  const StudyConfig cfg = bench_bed_config(seed, size_std);
  const study::StudyGeometry geo = bench_bed_geometry(cfg);
  study::StudyLog log({}, verbose);
  study::PackingInfo info;
  info.next_id = 1;
  study::Bed bed(study::make_study_simulation(cfg, geo, Particles{}), info, seed);
  study::PourState pour;
  study::pour_to(bed, cfg, geo, geo.target_surface, log, "bench bed: pouring", pour);
  study::settle(bed, cfg, cfg.study.settle_energy, log, "bench bed: settling");
  // Through the CSV text, so that a bed made here and one read from the cache are the same bits.
  return parse_particle_csv(particle_csv_text(bed.sim.particles()), "bench bed");
}

fs::path bench_bed_file(const fs::path &dir, std::uint64_t seed, double size_std) {
  const std::string sizes = size_std > 0 ? fmt::format("-sizes{}", size_std) : "";
  return dir / fmt::format("bed-seed{}{}-r{}.csv", seed, sizes, kBenchBedRecipe);
}

fs::path default_bench_bed_dir() { return fs::path(GRANLIFT_BINARY_DIR) / "bench-bed"; }

Particles bench_bed(const fs::path &dir, std::uint64_t seed, bool verbose, bool remake,
                    double size_std) {
  const fs::path file = bench_bed_file(dir, seed, size_std);
  if (!remake && fs::exists(file)) return read_particle_csv(file);
  if (verbose)
    fmt::print(stderr, "bench bed: {} {}; making it (seed {})\n", file.string(),
               remake ? "to be made anew" : "not there yet", seed);
  const Particles bed = make_bench_bed(seed, verbose, size_std);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(fmt::format("cannot create the bench bed folder '{}': {}", dir.string(),
                                 ec.message()));
  write_file_atomic(file, particle_csv_text(bed));
  if (verbose)
    fmt::print(stderr, "bench bed: {} grains written to {}\n", bed.size(), file.string());
  return bed;
}

} // namespace granlift
