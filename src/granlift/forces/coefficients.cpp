#include "granlift/forces/coefficients.hpp"

namespace granlift {

SpeciesTable assign_species(Particles &p, const Material &mat, int max_species) {
  SpeciesTable t;
  for (std::size_t i = 0; i < p.size(); ++i) {
    int s = 0;
    while (s < t.count() && !(t.radius[s] == p.radius[i] && t.density[s] == p.density[i]))
      ++s;
    if (s == t.count()) {
      if (s == max_species) {
        std::fill(p.species.begin(), p.species.end(), 0);
        return {};
      }
      t.radius.push_back(p.radius[i]);
      t.density.push_back(p.density[i]);
    }
    p.species[i] = std::uint8_t(s);
  }
  const int ns = t.count();
  t.grain.resize(std::size_t(ns) * ns);
  t.wall.resize(ns);
  for (int a = 0; a < ns; ++a) {
    const double ma = sphere_mass(2 * t.radius[a], t.density[a]);
    t.wall[a] = contact_coefficients(mat, t.radius[a], ma, rolling_mass_on_body(ma));
    for (int b = 0; b < ns; ++b) {
      const double mb = sphere_mass(2 * t.radius[b], t.density[b]);
      const double r_eff = t.radius[a] * t.radius[b] / (t.radius[a] + t.radius[b]);
      t.grain[a * ns + b] = contact_coefficients(mat, r_eff, ma * mb / (ma + mb),
                                                 rolling_mass(t.radius[a], ma, t.radius[b], mb));
    }
  }
  return t;
}

} // namespace granlift
