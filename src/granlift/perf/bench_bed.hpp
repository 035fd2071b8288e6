#pragma once
// The benchmark bed, made by granlift itself: about 16,000 grains of the default material poured
// and settled under gravity on a flat bottom plane in the benchmark box (0.06 x 0.015 m, 40 x 10
// d, periodic in x and y), by the study's own pouring passes and settling (study/protocol.hpp)
// from a seed. The same seed gives the same bed, bit for bit, on any thread count; a bed made
// once is cached as a particle CSV (io/particle_csv.hpp) and read back on later calls.
#include <cstdint>
#include <filesystem>

#include "granlift/core/particles.hpp"

namespace granlift {

inline constexpr std::uint64_t kBenchBedSeed = 1;
// The free surface the pouring aims at, in grain diameters above the bottom plane (about
// 16,000 grains at the poured solid fraction).
inline constexpr double kBenchBedSurfaceD = 35.0;
// Part of the cache file's name: raise it whenever the recipe (or an engine change that alters
// its bits) gives another bed, so that an old cache is never taken for the new one.
inline constexpr int kBenchBedRecipe = 3;

// Pours and settles the bed (a minute or two on one core), with progress lines on stderr when
// `verbose`. Group 0, ids from 1, velocities and spins as settled. `size_std` > 0: a bed of
// several sizes, the study's truncated normal (study.size_std, cut at the default 2 s; the
// experiment's beads: 0.0566), its contact coefficients per pair as in a study.
Particles make_bench_bed(std::uint64_t seed = kBenchBedSeed, bool verbose = true,
                         double size_std = 0.0);

// Where the bed of `seed` is cached in `dir`: bed-seed<S>-r<recipe>.csv, with sizes
// bed-seed<S>-sizes<s>-r<recipe>.csv.
std::filesystem::path bench_bed_file(const std::filesystem::path &dir,
                                     std::uint64_t seed = kBenchBedSeed, double size_std = 0.0);

// The cache folder compiled in: `bench-bed/` in the build folder.
std::filesystem::path default_bench_bed_dir();

// The bed of `seed`: read from bench_bed_file(dir, seed) if there (and not `remake`), else made
// and written there atomically (the folder created if needed) and returned. Concurrent callers
// may both make it; they write the same bits. Throws InputError when the folder cannot be created
// or written. The test suite remakes it: a cache left by an older engine whose changes altered
// the bed's bits (kBenchBedRecipe not raised) would otherwise stand in for this engine's bed.
Particles bench_bed(const std::filesystem::path &dir = default_bench_bed_dir(),
                    std::uint64_t seed = kBenchBedSeed, bool verbose = true,
                    bool remake = false, double size_std = 0.0);

} // namespace granlift
