#include "granlift/measure/angular_stress.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "granlift/geometry/distance.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Wrap an angle difference to (-π, π].
double wrap_difference(double a) {
  a = std::remainder(a, kTwoPi); // [-π, π]
  if (a <= -std::numbers::pi)
    a += kTwoPi;
  return a;
}
} // namespace

AngularStress::AngularStress(int bins, double width_rad) : bins_(bins), width_(width_rad) {
  if (bins < 1)
    throw std::invalid_argument("angular stress: bins must be at least 1");
  if (!(width_rad > 0))
    throw std::invalid_argument("angular stress: width must be positive");
  norm_ = std::sqrt(kTwoPi) / (bins_ * width_);
  reset();
}

void AngularStress::reset() {
  samples_ = 0;
  length_ = diameter_ = 0;
  fx_.assign(bins_, 0.0);
  fy_.assign(bins_, 0.0);
  fz_.assign(bins_, 0.0);
}

double AngularStress::angle_of(double dx, double dz) {
  // n(θ) = (-cos θ, 0, -sin θ) is the direction from the axis to the point.
  double t = std::atan2(-dz, -dx);
  if (t < 0)
    t += kTwoPi;
  if (t >= kTwoPi)
    t -= kTwoPi;
  return t;
}

void AngularStress::restore(const Sums &s) {
  const std::size_t m = std::size_t(bins_);
  if (s.fx.size() != m || s.fy.size() != m || s.fz.size() != m || s.samples < 0)
    throw std::invalid_argument("angular stress: sums of another size");
  samples_ = s.samples;
  length_ = s.length, diameter_ = s.diameter;
  fx_ = s.fx, fy_ = s.fy, fz_ = s.fz;
}

void AngularStress::begin(double length, double diameter) {
  if (!(length > 0) || !(diameter > 0))
    throw std::logic_error("angular stress: cylinder length and diameter must be positive");
  if (samples_ == 0) {
    length_ = length;
    diameter_ = diameter;
  } else if (length != length_ || diameter != diameter_) {
    throw std::logic_error(fmt::format(
        "angular stress: cylinder length {} m / diameter {} m differ from the earlier samples' "
        "{} m / {} m (call reset() first)",
        length, diameter, length_, diameter_));
  }
}

void AngularStress::add(double theta, const double f[3]) {
  // Visit only the bins within 8 ς (and one more), unless they cover the whole circle: the
  // weight beyond is below e^{-32} ≈ 1e-14 of the peak and the mass left out below 1e-15.
  const double dtheta = kTwoPi / bins_;
  const double inv2s2 = 1.0 / (2.0 * width_ * width_);
  const int half = int(std::ceil(8.0 * width_ / dtheta)) + 1;
  if (2 * half + 1 >= bins_) {
    for (int m = 0; m < bins_; ++m) {
      const double d = wrap_difference(theta - (m + 0.5) * dtheta);
      const double w = norm_ * std::exp(-d * d * inv2s2);
      fx_[m] += w * f[0];
      fy_[m] += w * f[1];
      fz_[m] += w * f[2];
    }
    return;
  }
  const int centre = int(std::floor(theta / dtheta));
  for (int k = centre - half; k <= centre + half; ++k) {
    const int m = ((k % bins_) + bins_) % bins_;
    const double d = wrap_difference(theta - (m + 0.5) * dtheta);
    const double w = norm_ * std::exp(-d * d * inv2s2);
    fx_[m] += w * f[0];
    fy_[m] += w * f[1];
    fz_[m] += w * f[2];
  }
}

void AngularStress::sample(std::span<const CylinderContact> contacts, double length,
                           double diameter) {
  begin(length, diameter);
  for (const CylinderContact &c : contacts)
    add(c.theta, c.force);
  ++samples_;
}

void AngularStress::sample(const Simulation &sim) {
  const auto &cyl = sim.setup().cylinder;
  if (!cyl)
    throw std::logic_error("angular stress: the simulation has no cylinder");
  const Box &box = sim.setup().box;
  const Simulation::Positions p = sim.positions();
  std::vector<double> contacts;  // θ and the force on the cylinder, in row order
  sim.for_each_body_contact(sim.cylinder_body(), [&](std::size_t i, const double *on_grain) {
    const AxisOffset o = cylinder_offset(box, *cyl, p.x[i], p.z[i]);
    contacts.insert(contacts.end(), {angle_of(o.dx, o.dz), -on_grain[0], -on_grain[1], -on_grain[2]});
  });
  if (const Domain *d = sim.domain())
    d->gather(contacts);  // every part's, in part order: the one-process rows, the same sums
  begin(box.length(1), 2.0 * cyl->radius);
  for (std::size_t k = 0; k < contacts.size(); k += 4)
    add(contacts[k], &contacts[k + 1]);
  ++samples_;
}

AngularStressResults AngularStress::results() const {
  AngularStressResults r;
  r.samples = samples_;
  const double dtheta = kTwoPi / bins_;
  r.bin_area = length_ * diameter_ * std::numbers::pi / bins_;
  const double inv_samples = samples_ > 0 ? 1.0 / double(samples_) : 0.0;
  const double inv_area = r.bin_area > 0 ? 1.0 / r.bin_area : 0.0;
  for (int m = 0; m < bins_; ++m) {
    const double th = (m + 0.5) * dtheta, c = std::cos(th), s = std::sin(th);
    const double fx = fx_[m] * inv_samples, fy = fy_[m] * inv_samples, fz = fz_[m] * inv_samples;
    const double fn = -(fx * -c + fz * -s); // f·(-n)
    const double ft = fx * s + fz * -c;     // f·t
    r.theta.push_back(th);
    r.sigma_n.push_back(fn * inv_area);
    r.sigma_t_signed.push_back(ft * inv_area);
    r.sigma_y.push_back(fy * inv_area);
    r.sigma_t.push_back(std::sqrt(ft * ft + fy * fy) * inv_area);
    r.force_x.push_back(fx);
    r.force_y.push_back(fy);
    r.force_z.push_back(fz);
  }
  return r;
}

void AngularStress::write_csv(const std::filesystem::path &file, double p0) const {
  if (!(p0 > 0))
    throw std::invalid_argument("angular stress: P0 must be positive");
  if (samples_ == 0)
    throw std::invalid_argument("angular stress: no sample to write");
  const AngularStressResults r = results();
  std::string text = "theta_rad,sigma_n_Pa,sigma_t_Pa,sigma_n_over_P0\n";
  for (int m = 0; m < bins_; ++m)
    text += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}\n", r.theta[m], r.sigma_n[m], r.sigma_t[m],
                        r.sigma_n[m] / p0);
  write_file_atomic(file, text);
}

double eq4_lift_over_buoyancy(std::span<const double> theta,
                              std::span<const double> sigma_n_over_p0) {
  if (theta.empty() || theta.size() != sigma_n_over_p0.size())
    throw std::invalid_argument("eq4_lift_over_buoyancy: theta and sigma need the same, "
                                "non-zero size");
  const double dtheta = kTwoPi / double(theta.size());
  double sum = 0;
  for (std::size_t m = 0; m < theta.size(); ++m) {
    const double s = std::sin(theta[m]);
    sum += sigma_n_over_p0[m] * s * s;
  }
  return sum * dtheta / std::numbers::pi;
}

} // namespace granlift
