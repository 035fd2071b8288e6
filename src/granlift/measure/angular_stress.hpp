#pragma once
// Angular distribution of the stress on the cylinder (paper Eq. A4, physics.md §4).
//
// Angle convention (physics.md §1): θ is the angle of a grain centre seen from the cylinder axis,
// θ = 0 upstream (the -x side), θ = +π/2 down (-z); outward normal n(θ) = (-cos θ, 0, -sin θ)
// and tangent t(θ) = dn/dθ = (sin θ, 0, -cos θ). Each grain-cylinder contact force f_i (the
// force of the grain ON the cylinder, the opposite of the engine's force on the grain) is
// spread over M bins at θm = (m + ½) 2π/M with the periodic Gaussian weight
//   w(θi - θm) = √(2π)/(M ς) exp(-(θi - θm)² / 2ς²),  θi - θm wrapped to (-π, π],
// which sums to 1 over the bins (to e^{-(Mς)²/2} ≈ 5e-18 for M = 64, ς = 8°, and 1e-15 for
// the tails beyond 8ς, which are left out), summed along y
// and averaged over samples: f(θm) = <Σi w f_i>. With the bin area A = L D π/M (L = Ly, the
// cylinder length; D its diameter):
//   σn(θm) = f(θm)·(-n(θm)) / A        compression positive,
//   σt(θm) = |f(θm) - (f(θm)·n) n| / A the paper's magnitude (includes the y component),
//   σt_signed(θm) = f(θm)·t(θm) / A    signed in-plane tangential stress,
//   σy(θm) = f_y(θm) / A               axial shear (zero on average by symmetry).
// Since Σm w = 1, Σm A (-σn n + σt_signed t + σy ŷ) is the total contact force on the cylinder.
#include <filesystem>
#include <numbers>
#include <span>
#include <vector>

namespace granlift {

class Simulation;

// One grain-cylinder contact for AngularStress::add_contact: the angle of the grain centre
// (physics.md §1 convention, any real value; it is wrapped) and the force on the cylinder [N].
struct CylinderContact {
  double theta = 0;
  double force[3] = {0, 0, 0};
};

struct AngularStressResults {
  std::vector<double> theta;                     // bin centres θm [rad]
  std::vector<double> sigma_n;                   // [Pa], compression positive
  std::vector<double> sigma_t;                   // |tangential part| [Pa] (physics.md §4.3, paper Eq. A4)
  std::vector<double> sigma_t_signed;            // f·t / A [Pa], t = dn/dθ
  std::vector<double> sigma_y;                   // f_y / A [Pa]
  std::vector<double> force_x, force_z, force_y; // <f(θm)>, summed along y [N]
  double bin_area = 0;                           // L D π / M [m²]
  long samples = 0;
};

class AngularStress {
public:
  // bins = M, width = ς [rad]. Throws std::invalid_argument for bins < 1 or width <= 0.
  explicit AngularStress(int bins = 64, double width_rad = 8.0 * std::numbers::pi / 180.0);

  // One sample: every grain-cylinder contact of the current step. Throws std::logic_error if
  // the simulation has no cylinder, or if L or D differ from those of earlier samples.
  void sample(const Simulation &sim);

  // The same from explicit contacts, for a cylinder of length L and diameter D [m]: begins a
  // sample, adds the contacts, ends it.
  void sample(std::span<const CylinderContact> contacts, double length, double diameter);

  void reset();
  long samples() const { return samples_; }
  int bins() const { return bins_; }

  // The running sums, for a checkpoint; restore() takes them back (same bins and width;
  // throws std::invalid_argument for sums of another length).
  struct Sums {
    long samples = 0;
    double length = 0, diameter = 0;
    std::vector<double> fx, fy, fz;
  };
  Sums sums() const { return {samples_, length_, diameter_, fx_, fy_, fz_}; }
  void restore(const Sums &s);
  double width() const { return width_; }
  AngularStressResults results() const;

  // `theta_rad,sigma_n_Pa,sigma_t_Pa,sigma_n_over_P0` (σt the magnitude), full precision,
  // atomically. Throws std::invalid_argument if P0 <= 0 or there is no sample.
  void write_csv(const std::filesystem::path &file, double p0) const;

  // Angle of a point at (dx, dz) from the axis (dx = x - cx with the periodic minimum image,
  // dz = z - cz), in [0, 2π).
  static double angle_of(double dx, double dz);

private:
  void begin(double length, double diameter);
  void add(double theta, const double force_on_cylinder[3]);

  int bins_;
  double width_;
  double norm_; // √(2π)/(M ς)
  double length_ = 0, diameter_ = 0;
  long samples_ = 0;
  std::vector<double> fx_, fy_, fz_; // Σ over samples of Σi w f_i
};

// Eq. (4) model (physics.md §4, paper Eq. 4): lift over buoyancy predicted from the no-gravity
// distribution σ̃n = σn/P0, (1/π) ∫_0^{2π} σ̃n(θ) sin²θ dθ, by the midpoint rule over M equal
// bins centred at `theta` (Δθ = 2π/M). Why: with σn = σ̃n ρg (h̃ + (D/2) sin θ), the normal
// force on the cylinder is ∫ σn (-n) L D/2 dθ, whose z component is L D/2 ∫ σn sin θ dθ; the
// h̃ term vanishes for an up/down-symmetric σ̃n and the rest, over the buoyancy ρ g π D² L/4,
// is (1/π) ∫ σ̃n sin²θ dθ (1 for σ̃n = 1, the hydrostatic case). Throws
// std::invalid_argument if the sizes differ or are 0.
double eq4_lift_over_buoyancy(std::span<const double> theta,
                              std::span<const double> sigma_n_over_p0);

} // namespace granlift
