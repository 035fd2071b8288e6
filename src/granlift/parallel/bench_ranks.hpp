#pragma once
// `mpirun -np N granlift bench`: the standard benchmark (perf/bed_benchmark.hpp) on N ranks,
// each a slab of the box (parallel/slab_domain.hpp), with what the halo costs. The grains'
// trajectories are the one-rank run's, bit for bit (its --final-state is the same file).
#include "granlift/perf/bench_command.hpp"

namespace granlift::parallel {

// Runs it and prints the report on rank 0. Returns the exit status.
int bench_on_ranks(const BenchOptions &opt);

} // namespace granlift::parallel
