#include "granlift/io/series.hpp"

#include <fmt/format.h>

#include "granlift/simulation.hpp"

namespace granlift {

std::string series_row(const Simulation &sim) {
  const auto cyl = sim.cylinder_force();
  const auto bottom = sim.setup().walls.empty() ? std::array<double, 3>{0, 0, 0}
                                                : sim.wall_force(0);
  std::int64_t contacts = sim.pair_contacts() + sim.cylinder_contacts();
  for (std::size_t k = 0; k < sim.setup().walls.size(); ++k) contacts += sim.wall_contacts(k);
  return fmt::format("{},{:.10g},{:.10g},{:.10g},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n",
                     sim.step_count(), sim.time(), sim.kinetic_energy(), sim.rotational_energy(),
                     contacts, cyl[0], cyl[1], cyl[2], bottom[0], bottom[2]);
}

} // namespace granlift
