#pragma once
// Material and the contact coefficients of physics.md §2 / paper Table I, derived from (E, nu, e, mu,
// d, rho_g), never typed in.
#include <cmath>
#include <numbers>

namespace granlift {

// physics.md §1: standard gravity [m/s^2], the one value every default and the study use.
inline constexpr double kGravity = 9.81;

struct Material {
  double diameter = 1.5e-3;  // d [m]
  double density = 2500.0;   // rho_g [kg/m^3]
  double young = 5e6;        // E [Pa]
  double poisson = 0.45;     // nu
  double restitution = 0.6;  // e
  double friction = 0.5;     // mu_g
};

// Coefficients of one contact type: kn = kn_star sqrt(dn), kt = kt_star sqrt(dn),
// gamma_n = gn_star dn^(1/4), gamma_t = gt_star dn^(1/4) (Eq. A1, Table I).
struct ContactCoefficients {
  double kn_star = 0;  // [N m^-3/2]
  double kt_star = 0;  // [N m^-3/2]
  double gn_star = 0;  // [kg s^-1 m^-1/4]
  double gt_star = 0;  // [kg s^-1 m^-1/4]
  double mu = 0;       // Coulomb friction coefficient
};

// beta = ln e / sqrt(ln^2 e + pi^2) (Table I caption); 0 for e = 1.
[[gnu::always_inline]] inline double damping_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

inline double sphere_mass(double diameter, double density) {
  return density * std::numbers::pi * diameter * diameter * diameter / 6.0;
}

// General Hertz-Mindlin coefficients for effective radius R*, effective mass m*, same material
// on both sides (LIGGGHTS hertz/history): E* = E/(2(1-nu^2)), G* = E/(4(2-nu)(1+nu)),
// kn* = 4/3 E* sqrt(R*), kt* = 8 G* sqrt(R*), gn* = -2 sqrt(5/6) beta sqrt(3/2 m* kn*),
// gt* = -2 sqrt(5/6) beta sqrt(m* kt*). For a wall take R* = r, m* = m (E* unchanged: the
// wall has the grain's moduli). Reduces to Table I for R* = d/4, m* = m/2 (grain-grain) and
// R* = d/2, m* = m (grain-cylinder).
[[gnu::always_inline]] inline ContactCoefficients hertz_mindlin_coefficients(const Material &mat, double r_eff,
                                                      double m_eff) {
  const double e_star = mat.young / (2.0 * (1.0 - mat.poisson * mat.poisson));
  const double g_star = mat.young / (4.0 * (2.0 - mat.poisson) * (1.0 + mat.poisson));
  const double beta = damping_beta(mat.restitution);
  ContactCoefficients c;
  c.kn_star = 4.0 / 3.0 * e_star * std::sqrt(r_eff);
  c.kt_star = 8.0 * g_star * std::sqrt(r_eff);
  c.gn_star = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(1.5 * m_eff * c.kn_star);
  c.gt_star = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(m_eff * c.kt_star);
  c.mu = mat.friction;
  return c;
}

// Table I, both columns, with the quantities `granlift check` reports.
struct TableI {
  ContactCoefficients grain_grain;
  ContactCoefficients grain_wall;
  double beta = 0;
  double grain_mass = 0;
  double rayleigh_time = 0;  // T_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766)
};

// Rayleigh time of the grain, the usual DEM bound on dt (Li et al. 2005 form).
inline double rayleigh_time(const Material &mat) {
  const double shear_modulus = mat.young / (2.0 * (1.0 + mat.poisson));
  const double r = 0.5 * mat.diameter;
  return std::numbers::pi * r * std::sqrt(mat.density / shear_modulus) /
         (0.1631 * mat.poisson + 0.8766);
}

inline TableI table_one(const Material &mat) {
  TableI t;
  t.grain_mass = sphere_mass(mat.diameter, mat.density);
  t.beta = damping_beta(mat.restitution);
  t.grain_grain = hertz_mindlin_coefficients(mat, mat.diameter / 4.0, t.grain_mass / 2.0);
  t.grain_wall = hertz_mindlin_coefficients(mat, mat.diameter / 2.0, t.grain_mass);
  t.rayleigh_time = rayleigh_time(mat);
  return t;
}

} // namespace granlift
