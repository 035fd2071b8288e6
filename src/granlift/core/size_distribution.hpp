#pragma once
// The distribution of the bulk grains' diameters, in units of the material's diameter d
// (physics.md §3, "Grain sizes"): x = d_i / d.
//   uniform           x uniform in [1 - p, 1 + p] (p = spread; p = 0: monodisperse)
//   truncated_normal  x = 1 + s z, z a standard normal truncated to |z| <= c (s = spread,
//                     c = cut): the sieved beads of an experiment, 530 ± 30 µm being
//                     s = 30 / 530 with c = 2
// Each law gives its draws from a stream of uniforms in [0, 1), its moments in closed form, and
// its largest diameter.
#include <cmath>
#include <numbers>

namespace granlift {

enum class SizeLaw { uniform, truncated_normal };

struct SizeDistribution {
  SizeLaw law = SizeLaw::uniform;
  double spread = 0; // p (uniform) or s (truncated normal)
  double cut = 2;    // c (truncated normal)

  // Largest and smallest x.
  double largest() const { return 1.0 + spread * (law == SizeLaw::uniform ? 1.0 : cut); }
  double smallest() const { return 2.0 - largest(); }

  // <z^2> of the law's shape (x = 1 + spread z): 1/3 for z uniform in [-1, 1]; for the
  // standard normal truncated to |z| <= c, 1 - 2 c phi(c) / (2 Phi(c) - 1).
  double shape_variance() const {
    if (law == SizeLaw::uniform) return 1.0 / 3.0;
    const double phi = std::exp(-0.5 * cut * cut) / std::sqrt(2.0 * std::numbers::pi);
    return 1.0 - 2.0 * cut * phi / std::erf(cut / std::numbers::sqrt2);
  }
  // Variance of x, and <x^3> (z is symmetric: its odd moments vanish).
  double variance() const { return spread * spread * shape_variance(); }
  double mean_cube() const {
    return law == SizeLaw::uniform ? 1.0 + spread * spread : 1.0 + 3.0 * variance();
  }

  // One x from `next()`, uniform in [0, 1): the uniform law takes one number; the truncated
  // normal two a try (Box-Muller's cosine branch), tried again outside the cut.
  template <class Next> double draw(Next &&next) const {
    if (law == SizeLaw::uniform) return 1.0 + spread * (2.0 * next() - 1.0);
    while (true) {
      const double u1 = next(), u2 = next();
      const double z = std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * std::numbers::pi * u2);
      if (std::fabs(z) <= cut) return 1.0 + spread * z;
    }
  }
};

} // namespace granlift
