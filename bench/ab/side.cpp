// One engine's side of bench/ab/ab.sh: compiled once against each engine, with SIDE naming
// its functions (the other engine's namespace is renamed on the command line).
#include "granlift/io/particle_csv.hpp"
#include "granlift/perf/bed_benchmark.hpp"

#define GL_CAT2(a, b) a##b
#define GL_CAT(a, b) GL_CAT2(a, b)

extern "C" {
void *GL_CAT(SIDE, _make)(const char *bed_csv, int tx, int ty, double z_cut) {
  const granlift::Particles bed = granlift::read_particle_csv(bed_csv);
  return new granlift::Simulation(granlift::make_bed_benchmark(bed, tx, ty, z_cut));
}
void GL_CAT(SIDE, _run)(void *sim, int steps) {
  static_cast<granlift::Simulation *>(sim)->run(steps);
}
unsigned long GL_CAT(SIDE, _count)(void *sim) {
  return static_cast<granlift::Simulation *>(sim)->particle_count();
}
// A few grains' positions, to check that both engines follow the same trajectory.
double GL_CAT(SIDE, _probe)(void *sim) {
  const granlift::Particles &p = static_cast<granlift::Simulation *>(sim)->particles();
  double s = 0;
  for (std::size_t i = 0; i < p.size(); i += 997)
    s += p.x[i] + p.z[i];
  return s;
}
void GL_CAT(SIDE, _free)(void *sim) { delete static_cast<granlift::Simulation *>(sim); }
}
