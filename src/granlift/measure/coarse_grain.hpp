#pragma once
// Coarse-grained fields on a grid (paper Eqs. A2-A3, Glasser & Goldhirsch; physics.md §4).
//
// Sampling points are the centres of nx × ny × nz equal cells of the box (x, y periodic, z
// bounded): x_a = lo + (a + ½) L/n. The averaging window at a point p is the ball of radius R
// about p, of volume V_w = 4/3 π R³ (also where it pokes out of the box along z: the solid
// fraction falls off there, as in the paper). Every grain and every contact is seen through
// all its periodic images in x and y, so windows wider than the box are handled too.
//
// Weights, per sample:
//   grain i      w_i(p) = V_i^in(p) / V_i, the fraction of the grain's volume inside the
//                window (exact sphere-sphere lens volume);
//   contact c    s_c(p), the fraction of its branch segment inside the window.
// Fields, per point (sums over samples denoted <>, S = number of samples):
//   solid fraction  φ = <Σ_i V_i w_i> / (S V_w)
//   mass density    ρ = <Σ_i m_i w_i> / (S V_w)
//   velocity        v = <Σ_i m_i w_i v_i> / <Σ_i m_i w_i>   (mass-weighted in space and time;
//                   0 where no grain ever entered the window: read φ to tell)
//   stress          σ = σ^k + σ^c, compression positive:
//     σ^k_ab = (<Σ_i m_i w_i v_ia v_ib> - <Σ_i m_i w_i> v_a v_b) / (S V_w)
//     σ^c_ab = <Σ_c s_c f_a l_b> / (S V_w)
//   pressure        P = tr σ / 3.
// For a pair contact, f is the force on grain i and l = x_i - x_j the branch vector (the
// engine's for_each_pair_contact convention). For a grain-body contact, f is the body's force
// on the grain and l = x_i - x_c, from the contact point x_c on the body's surface (the foot of
// the normal through the grain centre) to the centre.
//
// Sign (why + and not the - of the tensile convention): the Irving-Kirkwood / Love-Weber
// stress with tension positive is σ^tens = -(1/V) [Σ_i m_i v'_i ⊗ v'_i + ½ Σ_{i≠j} f_ij ⊗
// (x_i - x_j)], f_ij the force on i from j. Each pair appears twice in the double sum with the
// same product (f_ji = -f_ij, x_j - x_i = -(x_i - x_j)), hence one term f ⊗ l per contact. A
// repulsive (compressive) contact pushes i away from j: f ∥ +l, f·l > 0, so σ^tens < 0 as it
// must be. Compression positive is σ = -σ^tens = +(1/V)[Σ m v'⊗v' + Σ_c f ⊗ l]: a bed squeezed
// by its weight gives P > 0, and the kinetic (streaming) part adds to P like a gas pressure.
// Integrated over all space, a contact contributes ∫ s_c(p) dp / V_w = |l| V_w / (|l| V_w) = 1
// times f ⊗ l: the spatial integral of its stress is f ⊗ l.
//
// σ^c is not symmetric contact by contact (tangential forces); the fields report its
// symmetric part in `stress` and keep the full tensor in `stress_tensor`.
//
// The grid is laid out with x fastest: point (a, b, c) at index (c ny + b) nx + a, so the
// HDF5 datasets have shape (nz, ny, nx[, components]).
#include <array>
#include <cstddef>
#include <filesystem>
#include <vector>

#include "granlift/core/box.hpp"

namespace granlift {

class Simulation;
struct Particles;

// Volume of the intersection of two balls of radii R and r whose centres are `distance`
// apart [m³] (the lens formula; the smaller ball when one contains the other).
double sphere_intersection_volume(double distance, double R, double r);

// Fraction in [0, 1] of the segment from a to b that lies inside the ball (centre, R); 0 for
// a segment of zero length.
double segment_fraction_in_sphere(const double a[3], const double b[3], const double centre[3],
                                  double R);

struct FieldGridOptions {
  int nx = 120, ny = 3, nz = 120;
  double window_radius = 0; // R [m]; 0: the material's grain diameter d (physics.md §4: R = d)
  double far_field_vx = 0;  // U0 [m/s]: velocity of the far-field grains along x
  bool kinetic_stress = true;
};

struct FieldResults {
  int nx = 0, ny = 0, nz = 0;
  std::vector<double> x, y, z;              // point coordinates [m], nx / ny / nz values
  std::vector<double> solid_fraction;       // φ, one value per point
  std::vector<double> density;              // ρ [kg/m³]
  std::vector<double> velocity;             // cylinder (box) frame [m/s], 3 per point
  std::vector<double> velocity_grain_frame; // v - (U0, 0, 0) [m/s], 3 per point
  std::vector<double> stress;        // sym. part, xx,yy,zz,xy,xz,yz [Pa], compression positive
  std::vector<double> stress_tensor; // full σ_ab, 9 per point, row-major (a = force component)
  std::vector<double> pressure;      // tr σ / 3 [Pa]
  double window_radius = 0, far_field_vx = 0;
  long samples = 0;
  std::size_t index(int a, int b, int c) const { return (std::size_t(c) * ny + b) * nx + a; }
};

class FieldGrid {
public:
  // Throws std::invalid_argument for a non-positive cell count or window radius.
  FieldGrid(const Box &box, FieldGridOptions options);
  // As above, with a window radius of 0 resolved to the simulation's grain diameter.
  FieldGrid(const Simulation &sim, FieldGridOptions options);

  // One sample of the current state: every grain, every grain-grain contact and every
  // contact with the walls and the cylinder. In parallel over the grid's z layers (thread t of
  // nt fills the layers c with c % nt == t), so every point gets its terms in the same order
  // on any thread count: the same sums to the bit. On a part of a decomposed box, collective:
  // every part's terms gathered in the one-process order, the one-process sums on every part.
  void sample(const Simulation &sim);

  // The pieces of a sample, for synthetic data: add grains and contacts, then end_sample().
  // A contact's segment runs from `from` (the centre of the grain the force acts on) to
  // from - branch; `force` is the force on that grain [N].
  void add_grain(const double x[3], const double v[3], double radius, double mass) {
    add_grain(x, v, radius, mass, Layers{});
  }
  void add_contact(const double from[3], const double branch[3], const double force[3]) {
    add_contact(from, branch, force, Layers{});
  }
  void end_sample() { ++samples_; }

  void reset();
  long samples() const { return samples_; }
  const FieldGridOptions &options() const { return opt_; }

  // The running sums, for a checkpoint; restore() takes them back (same grid; throws
  // std::invalid_argument for sums of another length).
  const std::vector<double> &sums() const { return acc_; }
  void restore(long samples, const std::vector<double> &sums);
  FieldResults results() const;

  // Write the time-averaged fields to `h5_file` (datasets x, y, z, solid_fraction, density,
  // velocity, velocity_grain_frame, stress, pressure; attributes samples, window_radius,
  // far_field_vx, box_lo, box_hi) and an XDMF descriptor beside it (same name, extension
  // .xdmf) that refers to the HDF5 file by name. Both atomically (temporary file + rename).
  // Throws std::runtime_error naming the file on failure.
  void write(const std::filesystem::path &h5_file) const;

private:
  // The z layers c of the grid with c % every == first: the share of one thread in sample().
  struct Layers {
    int every = 1, first = 0;
    bool has(int c) const { return c % every == first; }
  };
  void add_grain(const double x[3], const double v[3], double radius, double mass, Layers mine);
  void add_contact(const double from[3], const double branch[3], const double force[3],
                   Layers mine);
  // One sample's terms in the one-process order: the grains (x, v, radius, mass: 8 values
  // each), then the contacts (from, branch, force: 9 values each) grain-grain, with each wall,
  // with the cylinder.
  struct SampleTerms {
    std::vector<double> grains, contacts;
  };
  static SampleTerms sample_terms(const Simulation &sim);
  // A sample's terms in the layers `mine`.
  void sample_layers(const SampleTerms &terms, Layers mine);

  static constexpr int kAcc = 20; // V, m, m v (3), m v v (6), f l (9)
  double *acc(std::size_t point) { return &acc_[point * kAcc]; }

  Box box_;
  FieldGridOptions opt_;
  double h_[3]; // cell sizes
  double window_volume_;
  long samples_ = 0;
  std::vector<double> acc_;
};

} // namespace granlift
