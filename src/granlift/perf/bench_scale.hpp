#pragma once
// `granlift bench --scale`: the scaling curve. The benchmark bed cut in z and tiled in x, y
// (make_bed_benchmark), from about 2,000 to 200,000 grains; cost per particle-step should stay
// flat. With several rounds every size runs once per round, the sizes in turn (so that a slow
// stretch of a noisy machine falls on all of them), and the table gives each size's median;
// peak RSS is that of the first round. Contacts per particle (mean over the run) show how much
// contact work a particle-step holds: the shallow cut beds, lightly confined and dragged by the
// bottom, loosen and keep fewer contacts than the full bed.
#include <cstdint>

#include "granlift/core/particles.hpp"

namespace granlift {

// Runs every size of `bed` at least `steps` steps and as many particle-steps as the whole bed
// does in `steps`, `rounds` times; prints the table on stdout (with `profile`, the cost of each
// stage too), and each run's cost on stderr when there are several rounds. Returns 0.
int bench_scale(const Particles &bed, std::int64_t steps, int rounds, bool profile);

} // namespace granlift
