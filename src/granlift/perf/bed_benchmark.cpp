#include "granlift/perf/bed_benchmark.hpp"

#include <algorithm>
#include <chrono>

namespace granlift {

Simulation make_bed_benchmark(const Particles &bed, int tiles_x, int tiles_y, double z_cut,
                              Domain *domain) {
  SimulationSetup s;
  s.box.lo[0] = s.box.lo[1] = s.box.lo[2] = 0.0;
  s.box.hi[0] = kBenchBoxX * tiles_x;
  s.box.hi[1] = kBenchBoxY * tiles_y;
  s.box.hi[2] = kBenchBoxZ;
  s.dt = 1e-5;
  s.skin = 0.1 * s.material.diameter;
  s.walls.push_back({0.0, true, 0.01, 0.0});
  Particles p;
  std::int64_t next_id = 1;
  for (int tx = 0; tx < tiles_x; ++tx)
    for (int ty = 0; ty < tiles_y; ++ty)
      for (std::size_t i = 0; i < bed.size(); ++i) {
        if (bed.z[i] >= z_cut)
          continue;
        const double pos[3] = {bed.x[i] + tx * kBenchBoxX, bed.y[i] + ty * kBenchBoxY, bed.z[i]};
        const double vel[3] = {bed.vx[i], bed.vy[i], bed.vz[i]};
        const double w[3] = {bed.wx[i], bed.wy[i], bed.wz[i]};
        p.push_back(next_id++, pos, vel, w, 2.0 * bed.radius[i], bed.density[i]);
      }
  Simulation sim(std::move(s), std::move(p), domain);
  sim.keep_pair_forces(false);  // as in a study between its samples
  return sim;
}

void set_rolling_friction(Simulation &sim, double mu_r) {
  Material m = sim.setup().material;
  m.rolling_friction = mu_r;
  sim.set_material(m);
}

BenchResult run_benchmark(Simulation &sim, std::int64_t steps) {
  BenchResult r;
  r.particles = sim.particles().size();
  r.steps = steps;
  const std::int64_t rebuilds0 = sim.rebuilds();
  double contacts = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step();
    contacts += double(sim.pair_contacts());
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.rebuilds = sim.rebuilds() - rebuilds0;
  r.particle_steps_per_s = double(r.particles) * double(steps) / r.wall_s;
  // Each grain-grain contact touches two grains.
  r.contacts_per_particle =
      2.0 * contacts / double(std::max<std::int64_t>(steps, 1)) / double(r.particles);
  return r;
}

} // namespace granlift
