#pragma once
// Material and the contact coefficients of physics.md §2 / paper Table I, derived from (E, nu, e, mu,
// d, rho_g), never typed in.
#include <cmath>
#include <numbers>

namespace granlift {

// physics.md §1: standard gravity [m/s^2], the one value every default and the study use.
inline constexpr double kGravity = 9.81;

// The contact law (physics.md §2): Hertz-Mindlin (paper Eq. A1, the default) or the linear
// spring-dashpot (LAMMPS hooke/history), both with tangential history and the Coulomb cap.
enum class ContactLaw { hertz_mindlin, linear };

struct Material {
  double diameter = 1.5e-3;  // d [m]
  double density = 2500.0;   // rho_g [kg/m^3]
  double young = 5e6;        // E [Pa] (Hertz-Mindlin)
  double poisson = 0.45;     // nu (Hertz-Mindlin)
  double restitution = 0.6;  // e
  double friction = 0.5;     // mu_g
  ContactLaw law = ContactLaw::hertz_mindlin;
  double contact_time = 0;   // t_c of a linear contact [s] (linear law)
  double rolling_friction = 0; // mu_r: the rolling resistance's cap (0: none, paper Eq. A1)
  double rolling_damping = 0.3; // zeta_r: its dashpot as a fraction of the rolling mode's critical
  bool operator==(const Material &) const = default;
};

// Coefficients of one contact type: kn = kn_star sqrt(dn), kt = kt_star sqrt(dn),
// gamma_n = gn_star dn^(1/4), gamma_t = gt_star dn^(1/4) (Eq. A1, Table I); for the linear law
// the same names hold the constant kn, kt [N/m], gamma_n, gamma_t [kg/s]. The rolling
// resistance's spring and dashpot scale alike: kr = kr_star sqrt(dn), gamma_r = gr_star dn^(1/4).
// T is double (ContactCoefficients: eight doubles, one cache line, gathered whole by the
// AVX-512 pass) or one value per lane (the pass's per-pair coefficients of polydisperse beds).
template <class T> struct CoefficientsOf {
  T kn_star = T(0);  // [N m^-3/2]
  T kt_star = T(0);  // [N m^-3/2]
  T gn_star = T(0);  // [kg s^-1 m^-1/4]
  T gt_star = T(0);  // [kg s^-1 m^-1/4]
  T mu = T(0);       // Coulomb friction coefficient
  T kr_star = T(0);  // rolling spring [N m^-3/2] (0 without rolling resistance)
  T gr_star = T(0);  // rolling dashpot [kg s^-1 m^-1/4]
  T mu_r = T(0);     // rolling friction coefficient: |Fr| <= mu_r |Fn|, torque R* |Fr|
};
using ContactCoefficients = CoefficientsOf<double>;

// beta = ln e / sqrt(ln^2 e + pi^2) (Table I caption); 0 for e = 1.
[[gnu::always_inline]] inline double damping_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

inline double sphere_mass(double diameter, double density) {
  return density * std::numbers::pi * diameter * diameter * diameter / 6.0;
}

// The rolling mode's mass of a pair (physics.md §2.11): I_r / R*^2, with I_r the pair's moment
// of inertia about the contact, 1 / I_r = 1 / (I_i + m_i r_i^2) + 1 / (I_j + m_j r_j^2) for
// spheres (I = 2/5 m r^2: each term 7/5 m r^2; Ai et al. 2011). On a body (fixed, R* = r): 7/5 m.
template <class T>
[[gnu::always_inline]] inline T rolling_mass(const T &ri, const T &mi, const T &rj, const T &mj) {
  const T r_eff = ri * rj / (ri + rj);
  const T inertia = 1.0 / (1.0 / (1.4 * mi * ri * ri) + 1.0 / (1.4 * mj * rj * rj));
  return inertia / (r_eff * r_eff);
}
inline double rolling_mass_on_body(double m) { return 1.4 * m; }

// What a law's coefficients take from the material alone, computed once (a logarithm and
// square roots); law_coefficients multiplies it by each contact's R* and m* factors.
//  - Hertz-Mindlin, same material on both sides (LIGGGHTS hertz/history):
//    E* = E/(2(1-nu^2)), G* = E/(4(2-nu)(1+nu)), kn* = 4/3 E* sqrt(R*), kt* = 8 G* sqrt(R*),
//    gn* = -2 sqrt(5/6) beta sqrt(3/2 m* kn*), gt* = -2 sqrt(5/6) beta sqrt(m* kt*). For a wall
//    take R* = r, m* = m (E* unchanged: the wall has the grain's moduli). Reduces to Table I
//    for R* = d/4, m* = m/2 (grain-grain) and R* = d/2, m* = m (grain-cylinder).
//  - linear spring-dashpot, from the contact time t_c and the restitution e (LAMMPS
//    hooke/history's usual choices): kn = m* (pi^2 + ln^2 e) / t_c^2, gamma_n = -2 m* ln e / t_c,
//    so that a normal impact lasts t_c and rebounds with e at every speed; kt = 2/7 kn,
//    gamma_t = gamma_n / 2.
//  - the rolling resistance from the normal stiffness kn* (either law; EPSD2, Wensrich &
//    Katterfeld 2012, as LIGGGHTS and LAMMPS `rolling sds`): kr* = 2.25 mu_r^2 kn* (the torque
//    spring kr R*^2 reaching its cap mu_r R* Fn over a rolling angle of about
//    Fn / (2.25 mu_r kn R*)), and a dashpot zeta_r of the rolling mode's critical one,
//    gamma_r = 2 zeta_r sqrt(kr m_r) = 3 zeta_r mu_r sqrt(kn* m_r) d^(1/4) for Hertz.
struct LawConstants {
  bool linear = false;
  double kn_per_root_r = 0, kt_per_root_r = 0, damping = 0;  // Hertz: 4/3 E*, 8 G*, -2 sqrt(5/6) beta
  double ln_e = 0, spring_factor = 0, contact_time = 0, contact_time_sq = 0;  // linear
  double mu = 0;
  double mu_r = 0, roll_spring = 0, roll_damping = 0;  // mu_r, 2.25 mu_r^2, 3 zeta_r mu_r
};

inline LawConstants law_constants(const Material &mat) {
  LawConstants k;
  k.linear = mat.law == ContactLaw::linear;
  k.mu = mat.friction;
  if (k.linear) {
    const double l = std::log(mat.restitution), tc = mat.contact_time;
    k.ln_e = l;
    k.spring_factor = std::numbers::pi * std::numbers::pi + l * l;
    k.contact_time = tc;
    k.contact_time_sq = tc * tc;
  } else {
    const double e_star = mat.young / (2.0 * (1.0 - mat.poisson * mat.poisson));
    const double g_star = mat.young / (4.0 * (2.0 - mat.poisson) * (1.0 + mat.poisson));
    k.kn_per_root_r = 4.0 / 3.0 * e_star;
    k.kt_per_root_r = 8.0 * g_star;
    k.damping = -2.0 * std::sqrt(5.0 / 6.0) * damping_beta(mat.restitution);
  }
  const double mr = mat.rolling_friction;
  if (mr != 0.0) { // none: the rolling fields stay zero
    k.mu_r = mr;
    k.roll_spring = 2.25 * mr * mr;
    k.roll_damping = 3.0 * mat.rolling_damping * mr;
  }
  return k;
}

// The coefficients of a contact of effective radius R* and mass m*, and its rolling part for
// rolling mass m_r (rolling_mass; none without mu_r). T: double or one contact per lane, the
// same IEEE operations in the same order (square roots: std::sqrt or, found by argument-
// dependent lookup, the lanes' own).
template <class T>
[[gnu::always_inline]] inline CoefficientsOf<T>
law_coefficients(const LawConstants &k, const T &r_eff, const T &m_eff, const T &m_roll) {
  using std::sqrt;
  CoefficientsOf<T> c;
  if (k.linear) {
    c.kn_star = m_eff * k.spring_factor / k.contact_time_sq;
    c.kt_star = 2.0 / 7.0 * c.kn_star;
    c.gn_star = -2.0 * m_eff * k.ln_e / k.contact_time;
    c.gt_star = 0.5 * c.gn_star;
  } else {
    c.kn_star = k.kn_per_root_r * sqrt(r_eff);
    c.kt_star = k.kt_per_root_r * sqrt(r_eff);
    c.gn_star = k.damping * sqrt(1.5 * m_eff * c.kn_star);
    c.gt_star = k.damping * sqrt(m_eff * c.kt_star);
  }
  c.mu = T(k.mu);
  if (k.mu_r != 0.0) {
    c.mu_r = T(k.mu_r);
    c.kr_star = k.roll_spring * c.kn_star;
    c.gr_star = k.roll_damping * sqrt(c.kn_star * m_roll);
  }
  return c;
}

// The coefficients of grains i and j from their radii and inverse masses (polydisperse beds).
template <class T>
[[gnu::always_inline]] inline CoefficientsOf<T>
grain_pair_coefficients(const LawConstants &k, const T &ri, const T &rj, const T &inv_mi,
                        const T &inv_mj) {
  const T r_eff = ri * rj / (ri + rj);
  const T m_eff = 1.0 / (inv_mi + inv_mj);
  const T m_roll = k.mu_r != 0.0 ? rolling_mass<T>(ri, 1.0 / inv_mi, rj, 1.0 / inv_mj) : T(0.0);
  return law_coefficients(k, r_eff, m_eff, m_roll);
}

// The coefficients of the material's law for effective radius R* and mass m*, and its rolling
// part for rolling mass m_r.
inline ContactCoefficients contact_coefficients(const Material &mat, double r_eff, double m_eff,
                                                double m_roll) {
  return law_coefficients(law_constants(mat), r_eff, m_eff, m_roll);
}

// The overlap at which a contact of coefficients `c` holds the static force `f` (the elastic
// part: Hertz (f / kn*)^(2/3), linear f / kn).
inline double static_overlap(const Material &mat, const ContactCoefficients &c, double f) {
  return mat.law == ContactLaw::linear ? f / c.kn_star : std::pow(f / c.kn_star, 2.0 / 3.0);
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
  const double r = mat.diameter / 2.0, m = t.grain_mass;
  t.grain_grain = contact_coefficients(mat, r / 2.0, m / 2.0, rolling_mass(r, m, r, m));
  t.grain_wall = contact_coefficients(mat, r, m, rolling_mass_on_body(m));
  t.rayleigh_time = rayleigh_time(mat);
  return t;
}

} // namespace granlift
