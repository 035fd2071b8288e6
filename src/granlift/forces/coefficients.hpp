#pragma once
// Where the force loops get their contact coefficients. Chosen once per step by the caller and
// passed as a template parameter, so the pair loop has no run-time dispatch (STYLE habit 2).
#include <cstdint>
#include <vector>

#include "granlift/core/material.hpp"
#include "granlift/core/particles.hpp"

namespace granlift {

// Each policy carries the law of its coefficients (`linear`: the linear spring-dashpot law,
// core/material.hpp) and whether it has a rolling resistance (`rolling`: mu_r > 0), the same
// for every contact of a pass.

// One grain kind (all diameters and densities equal): the two columns of Table I.
struct UniformCoefficients {
  ContactCoefficients grain, wall;
  bool linear = false, rolling = false;
  [[gnu::always_inline]] const ContactCoefficients &pair(std::uint32_t, std::uint32_t) const { return grain; }
  [[gnu::always_inline]] const ContactCoefficients &body(std::uint32_t) const { return wall; }
};

// A few kinds (e.g. bulk grains and the heavy lid): a table indexed by species.
struct SpeciesCoefficients {
  const ContactCoefficients *grain;  // ns x ns
  const ContactCoefficients *wall;   // ns
  const std::uint8_t *species;
  int ns;
  bool linear = false, rolling = false;
  [[gnu::always_inline]] const ContactCoefficients &pair(std::uint32_t i, std::uint32_t j) const {
    return grain[species[i] * ns + species[j]];
  }
  [[gnu::always_inline]] const ContactCoefficients &body(std::uint32_t i) const { return wall[species[i]]; }
};

// Continuous polydispersity: effective radius and mass per pair, from the law's material part
// computed once.
struct PairwiseCoefficients {
  LawConstants law;
  const double *radius, *inv_mass;
  bool linear, rolling; // material.law == ContactLaw::linear, mu_r > 0
  PairwiseCoefficients(const Material &material, const double *radius_, const double *inv_mass_)
      : law(law_constants(material)), radius(radius_), inv_mass(inv_mass_), linear(law.linear),
        rolling(law.mu_r > 0.0) {}
  [[gnu::always_inline]] ContactCoefficients pair(std::uint32_t i, std::uint32_t j) const {
    return grain_pair_coefficients(law, radius[i], radius[j], inv_mass[i], inv_mass[j]);
  }
  [[gnu::always_inline]] ContactCoefficients body(std::uint32_t i) const {
    const double m = 1.0 / inv_mass[i];
    return law_coefficients(law, radius[i], m, rolling ? rolling_mass_on_body(m) : 0.0);
  }
};

// Species table for a particle set: one species per distinct (diameter, density).
struct SpeciesTable {
  std::vector<double> radius, density;  // per species
  std::vector<ContactCoefficients> grain, wall;
  int count() const { return int(radius.size()); }
};

// Assigns p.species; returns the table. More than `max_species` kinds give an empty table
// (the caller then uses PairwiseCoefficients).
SpeciesTable assign_species(Particles &p, const Material &mat, int max_species = 16);

} // namespace granlift
