// The walls and the cylinder in the pair pass (body_rows): grains away from a body whose history
// is known to be zero are skipped, and that changes nothing. Over steps in which grains come
// into contact, stay and leave: every grain away from a body has a zero history with it, and
// everything equals the same rows with every history flag unknown before each call.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "granlift/forces/contact_forces.hpp"
#include "granlift/forces/coefficients.hpp"

namespace granlift {
namespace {

struct Column {
  Box box;
  Particles p;
  Bodies bodies;
  std::vector<Group> groups{Group{}};
  SpeciesTable table;

  Column() {
    box.hi[0] = 0.03, box.hi[1] = 0.01, box.hi[2] = 0.03;
    bodies.walls = {{0.0, true, 0.01, 0.0}, {0.03, false, -0.01, 0.0}};
    bodies.has_cylinder = true;
    bodies.cylinder = {0.015, 0.015, 0.004};
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0), vel(-0.05, 0.05);
    for (int k = 0; k < 3000; ++k) {
      const double x[3] = {0.03 * u(rng), 0.01 * u(rng), 0.03 * u(rng)};
      const double v[3] = {vel(rng), vel(rng), vel(rng)}, w[3] = {0, 0, 0};
      p.push_back(k, x, v, w, 1.5e-3, 2500);
    }
    table = assign_species(p, Material{});
  }
};

struct Rows {
  std::vector<BodyHistory> hist;
  std::vector<GrainLoad> load;
  BodyForces acc;
};

TEST(BodyRows, SkippingGrainsAwayFromTheBodiesChangesNothing) {
  Column c;
  const UniformCoefficients coef{c.table.grain[0], c.table.wall[0]};
  const double gravity[3] = {0, 0, -9.81};
  Rows fast, full;
  for (Rows *r : {&fast, &full}) {
    r->hist.resize(c.bodies.count());
    for (auto &h : r->hist)
      h.resize(c.p.size()), h.known_zero.assign(c.p.size(), 0);
    r->load.resize(c.p.size());
  }
  std::mt19937_64 rng(5);
  std::normal_distribution<double> jiggle(0.0, 2e-4);
  std::size_t left = 0; // grains whose history went from non-zero to zero
  for (int step = 0; step < 40; ++step) {
    for (auto &h : full.hist)
      std::fill(h.known_zero.begin(), h.known_zero.end(), 0);
    const std::vector<BodyHistory> before = fast.hist;
    for (Rows *r : {&fast, &full}) {
      r->acc = {};
      // Rows in uneven runs, as the blocks of the pair list cut them.
      for (std::size_t i0 = 0; i0 < c.p.size(); i0 += 173)
        body_rows(c.p, c.box, c.bodies, r->hist, c.groups, gravity, coef, 1e-5, r->load.data(),
                  i0, std::min(c.p.size(), i0 + 173), r->acc);
    }
    std::vector<double> fast_forces, full_forces;
    append_body_contacts(fast.hist, 0, c.p.size(), fast_forces);
    append_body_contacts(full.hist, 0, c.p.size(), full_forces);
    ASSERT_EQ(fast_forces, full_forces);
    for (std::size_t k = 0; k < c.bodies.count(); ++k) {
      ASSERT_EQ(fast.acc.contacts[k], full.acc.contacts[k]) << "body " << k;
      const BodyHistory &f = fast.hist[k], &g = full.hist[k];
      for (std::size_t i = 0; i < c.p.size(); ++i) {
        ASSERT_EQ(f.sx[i], g.sx[i]) << "body " << k << " grain " << i << " step " << step;
        ASSERT_EQ(f.sz[i], g.sz[i]) << "body " << k << " grain " << i << " step " << step;
        ASSERT_EQ(f.fz[i], g.fz[i]) << "body " << k << " grain " << i << " step " << step;
        left += before[k].sx[i] != 0.0 && f.sx[i] == 0.0;
      }
    }
    // Away from a body, a grain's history with it is zero (physics.md §2: a new contact starts
    // from a relaxed spring), whatever the skipping.
    for (std::size_t i = 0; i < c.p.size(); ++i) {
      const double r = c.p.radius[i], dx = c.p.x[i] - c.bodies.cylinder.cx,
                   dz = c.p.z[i] - c.bodies.cylinder.cz, reach = c.bodies.cylinder.radius + r;
      const bool touches[3] = {c.p.z[i] < r, c.p.z[i] > 0.03 - r,
                               dx * dx + dz * dz < reach * reach};
      for (std::size_t k = 0; k < 3; ++k) {
        if (touches[k])
          continue;
        const BodyHistory &h = fast.hist[k];
        for (const double v : {h.sx[i], h.sy[i], h.sz[i], h.fx[i], h.fy[i], h.fz[i]})
          ASSERT_EQ(v, 0.0) << "body " << k << " grain " << i << " step " << step;
      }
    }
    for (std::size_t i = 0; i < c.p.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        ASSERT_EQ(fast.load[i].f[a], full.load[i].f[a]) << "grain " << i;
        ASSERT_EQ(fast.load[i].t[a], full.load[i].t[a]) << "grain " << i;
      }
      c.p.x[i] = std::clamp(c.p.x[i] + jiggle(rng), 0.0, 0.03);
      c.p.z[i] = std::clamp(c.p.z[i] + jiggle(rng), 0.0, 0.03);
    }
  }
  EXPECT_GT(fast.acc.contacts[0] + fast.acc.contacts[1], 20);
  EXPECT_GT(fast.acc.contacts[2], 20);
  EXPECT_GT(left, 100u) << "grains must also leave the bodies";
}

} // namespace
} // namespace granlift
