#include "granlift/measure/coarse_grain.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <omp.h>

#include "granlift/geometry/distance.hpp"
#include "granlift/io/atomic_file.hpp"
#include "granlift/io/h5.hpp"
#include "granlift/io/xdmf.hpp"
#include "granlift/simulation.hpp"

namespace granlift {

double sphere_intersection_volume(double d, double R, double r) {
  if (d >= R + r)
    return 0.0;
  if (d <= std::fabs(R - r)) {
    const double s = std::min(R, r);
    return 4.0 / 3.0 * std::numbers::pi * s * s * s;
  }
  // Lens of two spherical caps (e.g. Weisstein, "Sphere-Sphere Intersection").
  const double a = R + r - d;
  return std::numbers::pi * a * a *
         (d * d + 2.0 * d * r - 3.0 * r * r + 2.0 * d * R + 6.0 * r * R - 3.0 * R * R) / (12.0 * d);
}

namespace {

// Fraction of the segment a + t e, t in [0, 1], inside the ball (c, R), with e = b - a and
// ee = |e|² > 0.
inline double segment_fraction(const double a[3], const double e[3], double ee, double px,
                               double py, double pz, double R2) {
  const double wx = a[0] - px, wy = a[1] - py, wz = a[2] - pz;
  const double be = e[0] * wx + e[1] * wy + e[2] * wz; // e·(a - p)
  const double cc = wx * wx + wy * wy + wz * wz - R2;
  const double disc = be * be - ee * cc;
  if (disc <= 0.0)
    return 0.0;
  const double sq = std::sqrt(disc);
  const double t1 = std::max(0.0, (-be - sq) / ee), t2 = std::min(1.0, (-be + sq) / ee);
  return t2 > t1 ? t2 - t1 : 0.0;
}

// Index range of the cell centres lo + (q + ½) h within [x0, x1].
inline void index_range(double x0, double x1, double lo, double h, int &q0, int &q1) {
  q0 = int(std::ceil((x0 - lo) / h - 0.5));
  q1 = int(std::floor((x1 - lo) / h - 0.5));
}

inline int wrap_index(int q, int n) {
  q %= n;
  return q < 0 ? q + n : q;
}

} // namespace

double segment_fraction_in_sphere(const double a[3], const double b[3], const double centre[3],
                                  double R) {
  const double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  if (!(ee > 0.0))
    return 0.0;
  return segment_fraction(a, e, ee, centre[0], centre[1], centre[2], R * R);
}

FieldGrid::FieldGrid(const Box &box, FieldGridOptions options) : box_(box), opt_(options) {
  if (opt_.nx < 1 || opt_.ny < 1 || opt_.nz < 1)
    throw std::invalid_argument(fmt::format("field grid: cell counts must be positive, got "
                                            "{} x {} x {}",
                                            opt_.nx, opt_.ny, opt_.nz));
  if (!(opt_.window_radius > 0))
    throw std::invalid_argument("field grid: the window radius must be positive");
  h_[0] = box_.length(0) / opt_.nx;
  h_[1] = box_.length(1) / opt_.ny;
  h_[2] = box_.length(2) / opt_.nz;
  const double R = opt_.window_radius;
  window_volume_ = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  reset();
}

namespace {
FieldGridOptions resolve(const Simulation &sim, FieldGridOptions o) {
  if (o.window_radius == 0)
    o.window_radius = sim.setup().material.diameter;
  return o;
}
} // namespace

FieldGrid::FieldGrid(const Simulation &sim, FieldGridOptions options)
    : FieldGrid(sim.setup().box, resolve(sim, options)) {}

void FieldGrid::restore(long samples, const std::vector<double> &sums) {
  if (sums.size() != acc_.size() || samples < 0)
    throw std::invalid_argument("fields: sums of another size");
  samples_ = samples;
  acc_ = sums;
}

void FieldGrid::reset() {
  samples_ = 0;
  acc_.assign(std::size_t(opt_.nx) * opt_.ny * opt_.nz * kAcc, 0.0);
}

void FieldGrid::add_grain(const double x[3], const double v[3], double radius, double mass,
                          Layers mine) {
  const double R = opt_.window_radius, reach = R + radius;
  const double vol = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const double m_per_vol = mass / vol;
  int q0[3], q1[3];
  for (int k = 0; k < 3; ++k)
    index_range(x[k] - reach, x[k] + reach, box_.lo[k], h_[k], q0[k], q1[k]);
  q0[2] = std::max(q0[2], 0);
  q1[2] = std::min(q1[2], opt_.nz - 1);
  const double vv[6] = {v[0] * v[0], v[1] * v[1], v[2] * v[2],
                        v[0] * v[1], v[0] * v[2], v[1] * v[2]};
  const double reach2 = reach * reach;
  for (int c = q0[2]; c <= q1[2]; ++c) {
    if (!mine.has(c))
      continue;
    const double dz = box_.lo[2] + (c + 0.5) * h_[2] - x[2];
    for (int b = q0[1]; b <= q1[1]; ++b) {
      const double dy = box_.lo[1] + (b + 0.5) * h_[1] - x[1];
      const double dyz2 = dy * dy + dz * dz;
      if (dyz2 >= reach2)
        continue;
      const std::size_t row = (std::size_t(c) * opt_.ny + wrap_index(b, opt_.ny)) * opt_.nx;
      for (int a = q0[0]; a <= q1[0]; ++a) {
        const double dx = box_.lo[0] + (a + 0.5) * h_[0] - x[0];
        const double d2 = dx * dx + dyz2;
        if (d2 >= reach2)
          continue;
        const double vin = sphere_intersection_volume(std::sqrt(d2), R, radius);
        if (vin <= 0.0)
          continue;
        const double mw = m_per_vol * vin;
        double *s = acc(row + wrap_index(a, opt_.nx));
        s[0] += vin;
        s[1] += mw;
        s[2] += mw * v[0];
        s[3] += mw * v[1];
        s[4] += mw * v[2];
        for (int k = 0; k < 6; ++k)
          s[5 + k] += mw * vv[k];
      }
    }
  }
}

void FieldGrid::add_contact(const double from[3], const double branch[3], const double force[3],
                            Layers mine) {
  const double e[3] = {-branch[0], -branch[1], -branch[2]}; // from -> from - branch
  const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  if (!(ee > 0.0))
    return;
  const double R = opt_.window_radius, R2 = R * R;
  int q0[3], q1[3];
  for (int k = 0; k < 3; ++k) {
    const double lo = std::min(from[k], from[k] + e[k]) - R;
    const double hi = std::max(from[k], from[k] + e[k]) + R;
    index_range(lo, hi, box_.lo[k], h_[k], q0[k], q1[k]);
  }
  q0[2] = std::max(q0[2], 0);
  q1[2] = std::min(q1[2], opt_.nz - 1);
  double fl[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      fl[3 * i + j] = force[i] * branch[j];
  for (int c = q0[2]; c <= q1[2]; ++c) {
    if (!mine.has(c))
      continue;
    const double pz = box_.lo[2] + (c + 0.5) * h_[2];
    for (int b = q0[1]; b <= q1[1]; ++b) {
      const double py = box_.lo[1] + (b + 0.5) * h_[1];
      const std::size_t row = (std::size_t(c) * opt_.ny + wrap_index(b, opt_.ny)) * opt_.nx;
      for (int a = q0[0]; a <= q1[0]; ++a) {
        const double px = box_.lo[0] + (a + 0.5) * h_[0];
        const double s = segment_fraction(from, e, ee, px, py, pz, R2);
        if (s <= 0.0)
          continue;
        double *t = acc(row + wrap_index(a, opt_.nx)) + 11;
        for (int k = 0; k < 9; ++k)
          t[k] += s * fl[k];
      }
    }
  }
}

namespace {

// Appends `mine` to `all`, on a part of a decomposed box every part's `mine` in part order.
void append_gathered(const Simulation &sim, std::vector<double> &mine, std::vector<double> &all) {
  if (const Domain *d = sim.domain())
    d->gather(mine);
  all.insert(all.end(), mine.begin(), mine.end());
  mine.clear();
}

} // namespace

FieldGrid::SampleTerms FieldGrid::sample_terms(const Simulation &sim) {
  const Particles &p = sim.particles();
  const Box &box = sim.setup().box;
  SampleTerms t;
  std::vector<double> mine;
  for (std::size_t i = sim.owned_rows().begin; i < sim.owned_rows().end; ++i) {
    const double r = p.radius[i];
    mine.insert(mine.end(), {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], r,
                             p.density[i] * 4.0 / 3.0 * std::numbers::pi * r * r * r});
  }
  append_gathered(sim, mine, t.grains);
  const auto contact = [&](std::size_t i, const double l[3], const double *force) {
    mine.insert(mine.end(), {p.x[i], p.y[i], p.z[i], l[0], l[1], l[2], force[0], force[1], force[2]});
  };
  sim.for_each_pair_contact([&](std::size_t i, std::size_t, const double *branch,
                                const double *force) { contact(i, branch, force); });
  append_gathered(sim, mine, t.contacts);
  const auto &walls = sim.setup().walls;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    sim.for_each_body_contact(k, [&](std::size_t i, const double *force) {
      const double l[3] = {0.0, 0.0, wall_offset(walls[k], p.z[i])};
      contact(i, l, force);
    });
    append_gathered(sim, mine, t.contacts);
  }
  if (const auto &cyl = sim.setup().cylinder) {
    sim.for_each_body_contact(sim.cylinder_body(), [&](std::size_t i, const double *force) {
      const AxisOffset o = cylinder_offset(box, *cyl, p.x[i], p.z[i]);
      const double rho = o.dist_hypot();
      if (!(rho > 0))
        return;
      const double s = 1.0 - cyl->radius / rho; // centre minus the nearest surface point
      const double l[3] = {s * o.dx, 0.0, s * o.dz};
      contact(i, l, force);
    });
    append_gathered(sim, mine, t.contacts);
  }
  return t;
}

void FieldGrid::sample(const Simulation &sim) {
  // What could throw, change state or talk to other parts does so here, before the threads:
  // the check that this step kept its pair forces, settling the state, the gathers.
  sim.require_pair_forces();
  const SampleTerms terms = sample_terms(sim);
#pragma omp parallel
  sample_layers(terms, Layers{omp_get_num_threads(), omp_get_thread_num()});
  end_sample();
}

void FieldGrid::sample_layers(const SampleTerms &t, Layers mine) {
  for (std::size_t k = 0; k < t.grains.size(); k += 8) {
    const double *g = &t.grains[k];
    add_grain(g, g + 3, g[6], g[7], mine);
  }
  for (std::size_t k = 0; k < t.contacts.size(); k += 9) {
    const double *c = &t.contacts[k];
    add_contact(c, c + 3, c + 6, mine);
  }
}

FieldResults FieldGrid::results() const {
  FieldResults r;
  r.nx = opt_.nx;
  r.ny = opt_.ny;
  r.nz = opt_.nz;
  r.samples = samples_;
  r.window_radius = opt_.window_radius;
  r.far_field_vx = opt_.far_field_vx;
  for (int a = 0; a < opt_.nx; ++a)
    r.x.push_back(box_.lo[0] + (a + 0.5) * h_[0]);
  for (int b = 0; b < opt_.ny; ++b)
    r.y.push_back(box_.lo[1] + (b + 0.5) * h_[1]);
  for (int c = 0; c < opt_.nz; ++c)
    r.z.push_back(box_.lo[2] + (c + 0.5) * h_[2]);
  const std::size_t n = std::size_t(opt_.nx) * opt_.ny * opt_.nz;
  r.solid_fraction.assign(n, 0.0);
  r.density.assign(n, 0.0);
  r.velocity.assign(3 * n, 0.0);
  r.velocity_grain_frame.assign(3 * n, 0.0);
  r.stress.assign(6 * n, 0.0);
  r.stress_tensor.assign(9 * n, 0.0);
  r.pressure.assign(n, 0.0);
  if (samples_ == 0)
    return r;
  const double norm = 1.0 / (double(samples_) * window_volume_);
  // Symmetric index pairs in the order xx, yy, zz, xy, xz, yz.
  constexpr int ia[6] = {0, 1, 2, 0, 0, 1}, ib[6] = {0, 1, 2, 1, 2, 2};
  for (std::size_t q = 0; q < n; ++q) {
    const double *s = &acc_[q * kAcc];
    r.solid_fraction[q] = s[0] * norm;
    r.density[q] = s[1] * norm;
    double v[3] = {0, 0, 0};
    if (s[1] > 0)
      for (int k = 0; k < 3; ++k)
        v[k] = s[2 + k] / s[1];
    for (int k = 0; k < 3; ++k)
      r.velocity[3 * q + k] = v[k];
    if (s[1] > 0) {
      r.velocity_grain_frame[3 * q + 0] = v[0] - opt_.far_field_vx;
      r.velocity_grain_frame[3 * q + 1] = v[1];
      r.velocity_grain_frame[3 * q + 2] = v[2];
    }
    double sig[9];
    for (int k = 0; k < 9; ++k)
      sig[k] = s[11 + k] * norm;
    if (opt_.kinetic_stress && s[1] > 0)
      for (int k = 0; k < 6; ++k) {
        const double kin = (s[5 + k] - s[1] * v[ia[k]] * v[ib[k]]) * norm;
        sig[3 * ia[k] + ib[k]] += kin;
        if (ia[k] != ib[k])
          sig[3 * ib[k] + ia[k]] += kin;
      }
    for (int k = 0; k < 9; ++k)
      r.stress_tensor[9 * q + k] = sig[k];
    for (int k = 0; k < 6; ++k)
      r.stress[6 * q + k] = 0.5 * (sig[3 * ia[k] + ib[k]] + sig[3 * ib[k] + ia[k]]);
    r.pressure[q] = (sig[0] + sig[4] + sig[8]) / 3.0;
  }
  return r;
}

namespace {

std::string xdmf_text(const FieldResults &r, const std::string &h5) {
  const std::string s3 = fmt::format("{} {} {}", r.nz, r.ny, r.nx);
  const auto item = [&](const std::string &dims, const char *set) {
    return xdmf::HdfData{dims, "Float", 8, h5, set};
  };
  xdmf::Document doc;
  doc.open("Grid", {{"Name", "fields"}, {"GridType", "Uniform"}});
  doc.element("Time", {{"Value", "0"}});
  doc.element("Topology", {{"TopologyType", "3DRectMesh"}, {"Dimensions", s3}});
  doc.open("Geometry", {{"GeometryType", "VXVYVZ"}});
  doc.data(item(std::to_string(r.nx), "x"));
  doc.data(item(std::to_string(r.ny), "y"));
  doc.data(item(std::to_string(r.nz), "z"));
  doc.close();
  for (const char *name : {"solid_fraction", "density", "pressure"})
    doc.attribute(name, "Scalar", item(s3, name));
  for (const char *name : {"velocity", "velocity_grain_frame"})
    doc.attribute(name, "Vector", item(s3 + " 3", name));
  // The six stress components as scalars (a hyperslab of the last axis of `stress`), so that no
  // reader has to guess an ordering of a symmetric tensor.
  const char *comp[6] = {"xx", "yy", "zz", "xy", "xz", "yz"};
  for (int k = 0; k < 6; ++k) {
    doc.open("Attribute", {{"Name", fmt::format("stress_{}", comp[k])},
                           {"AttributeType", "Scalar"},
                           {"Center", "Node"}});
    doc.open("DataItem",
             {{"ItemType", "HyperSlab"}, {"Dimensions", s3 + " 1"}, {"Type", "HyperSlab"}});
    doc.xml_data("3 4", fmt::format("0 0 0 {} 1 1 1 1 {} 1", k, s3));
    doc.data(item(s3 + " 6", "stress"));
    doc.close();
    doc.close();
  }
  return doc.text();
}

} // namespace

void FieldGrid::write(const std::filesystem::path &h5_file) const {
  const FieldResults r = results();
  h5::write_atomic(h5_file, [&](const h5::File &f) {
    const hsize_t nx = r.nx, ny = r.ny, nz = r.nz;
    h5::write<double>(f, "x", r.x);
    h5::write<double>(f, "y", r.y);
    h5::write<double>(f, "z", r.z);
    h5::write<double>(f, "solid_fraction", r.solid_fraction, {nz, ny, nx});
    h5::write<double>(f, "density", r.density, {nz, ny, nx});
    h5::write<double>(f, "velocity", r.velocity, {nz, ny, nx, 3});
    h5::write<double>(f, "velocity_grain_frame", r.velocity_grain_frame, {nz, ny, nx, 3});
    h5::write<double>(f, "stress", r.stress, {nz, ny, nx, 6});
    h5::write<double>(f, "pressure", r.pressure, {nz, ny, nx});
    const auto attribute = [&](const char *name, std::initializer_list<double> v) {
      h5::write_attribute(f, name, std::span<const double>(v.begin(), v.size()));
    };
    attribute("samples", {double(r.samples)});
    attribute("window_radius", {r.window_radius});
    attribute("far_field_vx", {r.far_field_vx});
    attribute("box_lo", {box_.lo[0], box_.lo[1], box_.lo[2]});
    attribute("box_hi", {box_.hi[0], box_.hi[1], box_.hi[2]});
  });
  std::filesystem::path xdmf = h5_file;
  xdmf.replace_extension(".xdmf");
  write_file_atomic(xdmf, xdmf_text(r, h5_file.filename().string()));
}

} // namespace granlift
