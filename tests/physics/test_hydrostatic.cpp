// Hydrostatic pressure (physics.md §6): in a periodic bed at rest under gravity the
// coarse-grained stress (Eqs. A2-A3, R = d) follows ρ g (H − z) away from the bottom and the
// surface, with ρ = φ ρg the measured bulk density. 5 %.
//
// Bed: 2100 grains in a 12 d × 8 d periodic box, dropped from a jittered loose lattice onto a
// bottom plane at z = 0 and settled (quenched, then free: see below). φ is the mean
// coarse-grained solid fraction of the bulk, more than 4 d from the bottom and the top grain.
// H, the free surface, is where φ falls to φ_bulk / 2 (a sharp interface smoothed by the window
// sits at half its density). The H of a uniform bed with the same mass, M / (ρ A), is 0.2 d
// lower (the bed is less dense against the flat bottom) and would put σzz about 7 % above
// ρ g (H − z) at 3 d below the surface; it is reported only.
//
// What is checked, and why σzz and not P: in a periodic box at rest ∂σzz/∂z = -ρ(z) g, so the
// plane-averaged σzz is fixed by the weight above and equals ρ g (H − z) wherever the density
// above is the bulk value. Checked to 5 % from 3 d above the bottom to 3 d below the surface
// (measured: 1.5 %). The pressure P = tr σ/3 = σzz (1 + 2K)/3, with K = (σxx + σyy)/(2σzz)
// the lateral stress ratio, which statics does not fix: it is set by the preparation and
// fluctuates from level to level in so small a box (measured K 0.64-1.01, mean 0.80, so
// P = 0.75-1.02 ρ g (H − z)). physics.md §6's "P(z) = ρ g (H − z)" holds for P only with K = 1;
// for P the test checks the bound 0.5 < P / ρ g (H − z) < 1.2 (0.25 < K < 1.3) and reports
// the profile.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "granlift/measure/coarse_grain.hpp"
#include "granlift/simulation.hpp"
#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

TEST(Hydrostatic, CoarseGrainedStressFollowsRhoGDepth) {
  const auto t0 = std::chrono::steady_clock::now();
  const Material mat;
  const double d = mat.diameter, g = 9.81;
  SimulationSetup setup;
  setup.box = test::make_box(12 * d, 8 * d, 36 * d);
  setup.walls = {PlaneWall{0.0, true}};
  setup.gravity = {0, 0, -g};
  Particles grains = test::random_lattice(setup.box, 2100, 17);
  double mass = 0;
  for (double m : grains.inv_mass)
    mass += 1.0 / m;
  const double weight = mass * g;
  Simulation sim(setup, std::move(grains));

  // Settling. Left alone, the bed rings in its vertical mode for a long time (period about
  // 80 ms, the bottom force still swinging by ±5 % of W after 60,000 steps; the δ^(1/4)
  // damping is weak at low frequency, see test_bed_at_rest). So, after the fall (8000 steps),
  // every velocity and spin is zeroed every 200 steps for 6000 steps (a kinetic-energy
  // quench), then the bed runs free for 4000 steps. Measured: bottom force within 0.3 % of W
  // from then on.
  sim.run(8000);
  for (int k = 0; k < 30; ++k) {
    Particles &p = sim.edit_particles();
    for (auto *v : {&p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz})
      std::fill(v->begin(), v->end(), 0.0);
    sim.particles_changed();
    sim.run(200);
  }
  sim.run(4000);
  const int steps = 18000;

  // Fields: R = d, Δx = Δy = d/2 (the windows of a level cover its whole plane, so the level
  // average is the plane average, not a sample of a few force chains), Δz = d/4; 10 samples
  // 100 steps apart.
  FieldGridOptions o;
  o.nx = 24;
  o.ny = 16;
  o.nz = 144;
  FieldGrid grid(sim, o);
  double worst_bottom = 0; // at rest: the bottom carries the weight at every sample
  for (int s = 0; s < 10; ++s) {
    sim.run(100);
    grid.sample(sim);
    worst_bottom = std::max(worst_bottom, std::fabs(-sim.wall_force(0)[2] / weight - 1));
  }
  ASSERT_LT(worst_bottom, 0.01) << "the bed is not at rest";
  const FieldResults r = grid.results();
  const int nz = r.nz, ncol = r.nx * r.ny;
  std::vector<double> phi(nz, 0), szz(nz, 0), sxy(nz, 0), p(nz, 0);
  for (int c = 0; c < nz; ++c) {
    for (int b = 0; b < r.ny; ++b)
      for (int a = 0; a < r.nx; ++a) {
        const std::size_t q = r.index(a, b, c);
        phi[c] += r.solid_fraction[q] / ncol;
        szz[c] += r.stress[6 * q + 2] / ncol;
        sxy[c] += 0.5 * (r.stress[6 * q + 0] + r.stress[6 * q + 1]) / ncol;
        p[c] += r.pressure[q] / ncol;
      }
  }
  const Particles &pp = sim.particles();
  const double top = *std::max_element(pp.z.begin(), pp.z.end());
  double phi_bulk = 0;
  int nb = 0;
  for (int c = 0; c < nz; ++c)
    if (r.z[c] > 4 * d && r.z[c] < top - 4 * d) {
      phi_bulk += phi[c];
      ++nb;
    }
  phi_bulk /= nb;
  const double rho = phi_bulk * mat.density;
  const double area = setup.box.length(0) * setup.box.length(1);
  const double H_mass = mass / (rho * area);
  // The free surface: where the coarse-grained φ, coming down from above, reaches φ_bulk / 2
  // (a sharp interface smoothed by the window is at half its density), linear interpolation.
  double H = 0;
  for (int c = nz - 1; c > 0; --c)
    if (phi[c - 1] >= 0.5 * phi_bulk && phi[c] < 0.5 * phi_bulk) {
      H = r.z[c - 1] +
          (phi[c - 1] - 0.5 * phi_bulk) / (phi[c - 1] - phi[c]) * (r.z[c] - r.z[c - 1]);
      break;
    }
  ASSERT_GT(H, 10 * d);

  // Mean lateral stress ratio over the checked range.
  double ksum = 0;
  int nk = 0;
  for (int c = 0; c < nz; ++c)
    if (r.z[c] >= 3 * d && r.z[c] <= H - 3 * d) {
      ksum += sxy[c] / szz[c];
      ++nk;
    }
  const double K = ksum / nk;

  double worst_zz = 0, p_lo = 1e300, p_hi = 0;
  int checked = 0;
  for (int c = 0; c < nz; ++c) {
    const double ref = rho * g * (H - r.z[c]);
    if (c % 8 == 0)
      std::printf("[ hydrostatic ] z = %5.2f d  phi %.3f  szz/ref %.4f  P/ref %.4f  K %.3f\n",
                  r.z[c] / d, phi[c], ref > 0 ? szz[c] / ref : 0.0, ref > 0 ? p[c] / ref : 0.0,
                  szz[c] > 0 ? sxy[c] / szz[c] : 0.0);
    if (r.z[c] < 3 * d || r.z[c] > H - 3 * d)
      continue;
    ++checked;
    worst_zz = std::max(worst_zz, std::fabs(szz[c] / ref - 1));
    p_lo = std::min(p_lo, p[c] / ref);
    p_hi = std::max(p_hi, p[c] / ref);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ hydrostatic ] %zu grains, %d steps, bottom force within %.1e of W; phi_bulk %.4f, "
              "H %.2f d (top "
              "grain %.2f d, H from the mass %.2f d), K %.3f; over %d levels in [3 d, H - 3 d]: "
              "worst |szz/(rho g (H-z)) "
              "- 1| = %.4f, P/(rho g (H-z)) in [%.3f, %.3f]; %.1f s\n",
              pp.size(), steps, worst_bottom, phi_bulk, H / d, top / d, H_mass / d, K, checked,
              worst_zz, p_lo, p_hi, wall_s);
  EXPECT_GT(checked, 40);
  EXPECT_GT(phi_bulk, 0.55);
  EXPECT_LT(phi_bulk, 0.66);
  EXPECT_LT(worst_zz, 0.05);
  EXPECT_GT(p_lo, 0.5);
  EXPECT_LT(p_hi, 1.2);
}

} // namespace
} // namespace granlift
