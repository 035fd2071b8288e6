// Periodic shift invariance: a contact reached through the periodic faces (x, y; physics.md §1) is
// the same contact as inside the box. Binary collisions, head-on and oblique (friction,
// spin), across x, across y and across the x-y corner, equal their interior twin; a sheared
// contact dragged across x = hi or y = hi keeps its tangential history. Agreement to 1e-12
// relative (1e-11 on the forces of the squeezed contact, see there), not to the bit: a
// position across a face is another floating-point number (x + L, rounded), and the engine
// wraps positions at rebuilds.
#include <array>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

using test::near_rel;
using V3 = std::array<double, 3>;

constexpr double kRel = 1e-12;

V3 add(V3 a, V3 b, double s = 1.0) { return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]}; }

struct Views {
  V3 x, v, w, f, t;
};
Views grain(const Simulation &sim, std::int64_t id) {
  const Particles &p = sim.particles();
  const std::size_t i = sim.index_of(id);
  return {{p.x[i], p.y[i], p.z[i]},
          {p.vx[i], p.vy[i], p.vz[i]},
          {p.wx[i], p.wy[i], p.wz[i]},
          {p.fx[i], p.fy[i], p.fz[i]},
          {p.tx[i], p.ty[i], p.tz[i]}};
}

// Positions equal modulo the box: the x and y separations, taken to their nearest image,
// below kRel L; z equal to kRel of the box height.
::testing::AssertionResult same_place(const Box &box, V3 periodic, V3 interior, V3 shift,
                                      const std::string &what) {
  const V3 d{box.min_image(0, periodic[0] - interior[0] - shift[0]),
             box.min_image(1, periodic[1] - interior[1] - shift[1]),
             periodic[2] - interior[2] - shift[2]};
  for (int a = 0; a < 3; ++a)
    if (std::fabs(d[a]) > kRel * box.length(a))
      return ::testing::AssertionFailure()
             << fmt::format("{}: axis {} differs by {:.3e} m modulo the box ({} vs {})", what, a,
                            d[a], periodic[a], interior[a]);
  return ::testing::AssertionSuccess();
}

V3 wrapped(const Box &box, V3 x) { return {box.wrap(0, x[0]), box.wrap(1, x[1]), x[2]}; }

// ---------------------------------------------------------------------------------------------
// Binary collisions.

enum class Across { x, y, corner };

struct Collision {
  Across across;
  bool oblique;
};

std::string across_name(Across a) { return a == Across::x ? "x" : a == Across::y ? "y" : "corner"; }

constexpr double kApproach = 0.1; // each grain's speed towards the other [m/s]
constexpr double kDrift = 0.5;    // common speed along the line, carries the pair across [m/s]

struct Pair2 {
  SimulationSetup setup;
  Particles particles;
};

// Two grains 1.6137 mm apart on a line along `across` through the midpoint `mid`, approaching;
// the oblique case adds an impact parameter of d/2 (out of the line, partly along z), sideways
// velocities and spins. The gap is not a round number on purpose: with 1.6 mm the head-on pair
// touches after exactly 50 steps, where one twin sees an overlap of ~1e-19 m (round-off) and
// the other none. The damping γn ∝ δ^(1/4) (physics.md §2) is then not small: one step of it at
// δ = 1e-19 m changes the rebound speed by ~1e-6 relative. That is the contact law, not the
// periodic image; a generic gap puts first touch mid-step.
Pair2 collision(const Collision &c, V3 mid) {
  const double d = Material{}.diameter;
  Pair2 out;
  out.setup.box = test::make_box(0.01, 0.01, 0.01);
  out.setup.gravity = {0, 0, 0};
  const double s = std::sqrt(0.5);
  const V3 u = c.across == Across::x   ? V3{1, 0, 0}
               : c.across == Across::y ? V3{0, 1, 0}
                                       : V3{s, s, 0};
  const V3 side{-u[1], u[0], 0}; // horizontal, normal to u
  V3 xa = add(mid, u, -0.80685e-3), xb = add(mid, u, 0.80685e-3);
  V3 va{(kDrift + kApproach) * u[0], (kDrift + kApproach) * u[1], 0};
  V3 vb{(kDrift - kApproach) * u[0], (kDrift - kApproach) * u[1], 0};
  V3 wa{0, 0, 0}, wb{0, 0, 0};
  if (c.oblique) {
    const V3 off = add(V3{0, 0, 0.8 * 0.5 * d}, side, 0.6 * 0.5 * d);
    xb = add(xb, off);
    va = add(va, V3{0.02 * side[0], 0.02 * side[1], -0.03});
    vb = add(vb, V3{-0.01 * side[0], -0.01 * side[1], 0.02});
    wa = {30, -20, 50};
    wb = {-40, 10, 25};
  }
  const Box &box = out.setup.box;
  test::add_grain(out.particles, 1, wrapped(box, xa), va, wa);
  test::add_grain(out.particles, 2, wrapped(box, xb), vb, wb);
  return out;
}

class BinaryCollision : public ::testing::TestWithParam<Collision> {};

TEST_P(BinaryCollision, AcrossThePeriodicFaceEqualsInsideTheBox) {
  const Collision c = GetParam();
  const V3 mid_in{5e-3, 5e-3, 5e-3};
  // The periodic twin's midpoint lies on the face(s): x = hi, y = hi, or the corner.
  const V3 mid_per{c.across == Across::y ? 5e-3 : 10e-3, c.across == Across::x ? 5e-3 : 10e-3,
                   5e-3};
  const V3 shift = add(mid_per, mid_in, -1.0);
  Pair2 in = collision(c, mid_in), per = collision(c, mid_per);
  Simulation si(in.setup, in.particles), sp(per.setup, per.particles);
  const Box &box = sp.setup().box;

  bool touched = false, wrapped_a = false;
  for (int s = 0; s < 400; ++s) {
    si.step();
    sp.step();
    touched |= sp.pair_contacts() > 0;
    ASSERT_EQ(si.pair_contacts(), sp.pair_contacts()) << "step " << s;
    // Grain 1 starts 0.8 mm before the face and is carried across it.
    const V3 x1 = grain(sp, 1).x;
    wrapped_a |= (c.across != Across::y && x1[0] < 5e-3) || (c.across != Across::x && x1[1] < 5e-3);
  }
  ASSERT_TRUE(touched) << "the grains never met";
  ASSERT_EQ(sp.pair_contacts(), 0) << "still in contact: the collision is not over";
  EXPECT_TRUE(wrapped_a) << "grain 1 was never carried across the face";

  for (std::int64_t id : {1, 2}) {
    const Views a = grain(sp, id), b = grain(si, id);
    const std::string who = fmt::format("grain {}", id);
    EXPECT_TRUE(near_rel(a.v, b.v, kRel, kApproach, who + " velocity"));
    EXPECT_TRUE(near_rel(a.w, b.w, kRel, kApproach / (0.5 * Material{}.diameter), who + " spin"));
    EXPECT_TRUE(same_place(box, a.x, b.x, shift, who + " position"));
  }
  // A real collision: the pair separates after it, at about e times the approach speed.
  const V3 dv = add(grain(si, 2).v, grain(si, 1).v, -1.0);
  const V3 dx = add(grain(si, 2).x, grain(si, 1).x, -1.0);
  const double separating = (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]) / test::norm(dx);
  EXPECT_GT(separating, 0.2 * 2 * kApproach);
  if (c.oblique) {
    EXPECT_GT(test::norm(add(grain(si, 1).w, V3{30, -20, 50}, -1.0)), 1.0) << "spin unchanged";
  }
}

std::vector<Collision> collisions() {
  std::vector<Collision> out;
  for (Across a : {Across::x, Across::y, Across::corner})
    for (bool oblique : {false, true})
      out.push_back({a, oblique});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Faces, BinaryCollision, ::testing::ValuesIn(collisions()),
                         [](const ::testing::TestParamInfo<Collision> &info) {
                           return fmt::format("across_{}_{}", across_name(info.param.across),
                                              info.param.oblique ? "oblique" : "head_on");
                         });

// ---------------------------------------------------------------------------------------------
// A sheared contact dragged across the face. A is prescribed (velocity kCarry + kShear along
// the axis, no spin); B is a lid grain carried at kCarry with its spin held, free along z,
// squeezed between A and a top wall, 0.2 mm behind A along the axis. A reaches the face after
// ~100 steps, B after ~300: in between the pair straddles the face and, at every rebuild, one
// of them has been wrapped. The spring (about 4e-6 m at the end, below the Coulomb limit)
// and the forces must follow the interior twin step by step.

constexpr double kCarry = 0.1;  // [m/s]
constexpr double kShear = 1e-3; // [m/s]

Pair2 dragged(int axis, double lead) {
  const Material mat;
  const double d = mat.diameter, r = 0.5 * d, overlap = 2e-5, wall_overlap = 1.6e-5;
  const double behind = 0.2e-3;
  Pair2 out;
  SimulationSetup &s = out.setup;
  s.box = test::make_box(0.01, 0.01, 0.01);
  s.gravity = {0, 0, 0};
  V3 va{0, 0, 0}, vb{0, 0, 0};
  va[axis] = kCarry + kShear;
  vb[axis] = kCarry;
  s.groups = {Group{}, test::kinematic_group(Motion::prescribed, va[0], va[1]),
              test::kinematic_group(Motion::lid, vb[0], vb[1])};
  V3 xa{5.5e-3, 5.5e-3, 4e-3};
  xa[axis] = lead;
  V3 xb = xa;
  xb[axis] -= behind;
  xb[2] += std::sqrt((d - overlap) * (d - overlap) - behind * behind);
  s.walls = {PlaneWall{xb[2] + r - wall_overlap, false}};
  test::add_grain(out.particles, 1, wrapped(s.box, xa), va, {}, 1);
  test::add_grain(out.particles, 2, wrapped(s.box, xb), vb, {}, 2);
  return out;
}

class DraggedContact : public ::testing::TestWithParam<int> {};

TEST_P(DraggedContact, KeepsItsHistoryAcrossTheFace) {
  const int axis = GetParam();
  const double hi = 0.01;
  Pair2 per = dragged(axis, hi - 0.1e-3), in = dragged(axis, 0.5 * hi - 0.1e-3);
  V3 shift{0, 0, 0};
  shift[axis] = 0.5 * hi;
  Simulation sp(per.setup, per.particles), si(in.setup, in.particles);
  const Box &box = sp.setup().box;
  const TableI table = table_one(sp.setup().material);
  const double contact_force = table.grain_grain.kn_star * std::pow(2e-5, 1.5); // ~7e-3 N

  bool straddled = false;
  for (int s = 0; s < 400; ++s) {
    if (s % 5 == 0) { // the same forced rebuilds in both twins: each one wraps what crossed
      sp.rebuild();
      si.rebuild();
    }
    sp.step();
    si.step();
    const auto hp = sp.pair_history(1, 2), hi_ = si.pair_history(1, 2);
    ASSERT_TRUE(hp && hi_) << "pair left the list at step " << s;
    ASSERT_EQ(sp.pair_contacts(), 1) << "contact lost at step " << s;
    ASSERT_TRUE(near_rel(*hp, *hi_, kRel, 1e-12, fmt::format("spring at step {}", s)));
    ASSERT_TRUE(near_rel(sp.body_history(0, 2), si.body_history(0, 2), kRel, 1e-12,
                         fmt::format("wall spring at step {}", s)));
    for (std::int64_t id : {1, 2}) {
      const Views a = grain(sp, id), b = grain(si, id);
      const std::string who = fmt::format("grain {} at step {}", id, s);
      // Forces to 1e-11 of the contact force scale (the net force on B is a small difference of
      // contact forces; their round-off is relative to them). Not 1e-12: Fn ∝ δ^3/2 with the
      // overlap δ = 2e-5 m taken from coordinates near 1e-2 m, so one ulp of a coordinate is
      // ~1e-13 of δ; the twins' positions drift apart by a few ulp over the run (measured:
      // 1.06e-12 on Fn at worst).
      ASSERT_TRUE(near_rel(a.f, b.f, 10 * kRel, contact_force, who + " force"));
      ASSERT_TRUE(near_rel(a.t, b.t, 10 * kRel, contact_force * 0.75e-3, who + " torque"));
      ASSERT_TRUE(near_rel(a.v, b.v, kRel, kCarry, who + " velocity"));
      ASSERT_TRUE(same_place(box, a.x, b.x, shift, who + " position"));
    }
    const double a1 = grain(sp, 1).x[axis], b1 = grain(sp, 2).x[axis];
    straddled |= a1 < 1e-3 && b1 > 9e-3;
  }
  EXPECT_TRUE(straddled) << "the pair never straddled the face";
  EXPECT_LT(grain(sp, 2).x[axis], 1e-3) << "B was not carried across";
  // The spring is loaded and still sticking: |s| well below mu kn* δ / kt*.
  const double s_end = test::norm(*sp.pair_history(1, 2));
  EXPECT_GT(s_end, 0.5 * kShear * sp.setup().dt * 400);
  EXPECT_LT(s_end,
            table.grain_grain.mu * table.grain_grain.kn_star * 1.5e-5 / table.grain_grain.kt_star);
}

INSTANTIATE_TEST_SUITE_P(Axes, DraggedContact, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int> &info) {
                           return info.param == 0 ? "across_x" : "across_y";
                         });

} // namespace
} // namespace granlift
