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

// Continuous polydispersity: effective radius and mass per pair.
struct PairwiseCoefficients {
  Material material;
  const double *radius, *inv_mass;
  bool linear = false, rolling = false; // material.law == ContactLaw::linear, mu_r > 0
  [[gnu::always_inline]] ContactCoefficients pair(std::uint32_t i, std::uint32_t j) const {
    const double r_eff = radius[i] * radius[j] / (radius[i] + radius[j]);
    const double m_eff = 1.0 / (inv_mass[i] + inv_mass[j]);
    // The rolling mass only where it is used (contact_coefficients adds no rolling part
    // without mu_r).
    const double m_roll =
        rolling ? rolling_mass(radius[i], 1.0 / inv_mass[i], radius[j], 1.0 / inv_mass[j]) : 0.0;
    return contact_coefficients(material, r_eff, m_eff, m_roll);
  }
  [[gnu::always_inline]] ContactCoefficients body(std::uint32_t i) const {
    const double m = 1.0 / inv_mass[i];
    return contact_coefficients(material, radius[i], m, rolling ? rolling_mass_on_body(m) : 0.0);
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
