// Coarse-grained fields (paper Eqs. A2-A3, physics.md §4) against closed forms. Each check states
// its tolerance and why. The hydrostatic bed is in tests/physics/test_hydrostatic.cpp.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <omp.h>
#include <unistd.h>

#include "granlift/io/atomic_file.hpp"
#include "granlift/measure/coarse_grain.hpp"
#include "granlift/simulation.hpp"
#include "invariance/invariance_util.hpp"

namespace granlift {
namespace {

constexpr double kPi = std::numbers::pi;

double ball(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

// Lens volume: the limits and the equal-radius closed form π (4R + d)(2R - d)²/12; round-off.
TEST(CoarseGrain, SphereIntersectionVolumeClosedForms) {
  const double R = 1.3, r = 0.4;
  EXPECT_DOUBLE_EQ(sphere_intersection_volume(0.0, R, r), ball(r));
  EXPECT_DOUBLE_EQ(sphere_intersection_volume(0.5, R, r), ball(r));
  EXPECT_EQ(sphere_intersection_volume(R + r, R, r), 0.0);
  EXPECT_EQ(sphere_intersection_volume(2.0, R, r), 0.0);
  // Continuous where the small ball starts to poke out (d = R - r) and symmetric in R, r.
  EXPECT_NEAR(sphere_intersection_volume(R - r + 1e-12, R, r), ball(r), 1e-10 * ball(r));
  EXPECT_NEAR(sphere_intersection_volume(1.1, R, r), sphere_intersection_volume(1.1, r, R), 1e-14);
  for (double d : {0.1, 0.7, 1.5, 1.99}) {
    const double ref = kPi * (4.0 + d) * (2.0 - d) * (2.0 - d) / 12.0;
    EXPECT_NEAR(sphere_intersection_volume(d, 1.0, 1.0), ref, 1e-14) << d;
  }
  // Monte Carlo cross-check at one intermediate distance: 2e5 points, 3σ ≈ 1 % of the lens.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double d = 1.2;
  long in = 0, n = 200000;
  for (long k = 0; k < n; ++k) {
    const double x = r * u(rng), y = r * u(rng), z = r * u(rng);
    if (x * x + y * y + z * z < r * r && (x + d) * (x + d) + y * y + z * z < R * R)
      ++in;
  }
  const double mc = double(in) / n * 8 * r * r * r;
  EXPECT_NEAR(sphere_intersection_volume(d, R, r), mc, 0.02 * mc);
}

TEST(CoarseGrain, SegmentFractionInSphere) {
  const double c[3] = {0, 0, 0};
  const double a[3] = {-2, 0, 0}, b[3] = {2, 0, 0};
  EXPECT_NEAR(segment_fraction_in_sphere(a, b, c, 1.0), 0.5, 1e-15);
  const double a2[3] = {-0.2, 0.1, 0}, b2[3] = {0.3, 0.2, 0.1};
  EXPECT_EQ(segment_fraction_in_sphere(a2, b2, c, 1.0), 1.0);
  const double a3[3] = {-2, 1.5, 0}, b3[3] = {2, 1.5, 0};
  EXPECT_EQ(segment_fraction_in_sphere(a3, b3, c, 1.0), 0.0);
  const double a4[3] = {0, 0, 0}, b4[3] = {0, 0, 4}; // starts at the centre
  EXPECT_NEAR(segment_fraction_in_sphere(a4, b4, c, 1.0), 0.25, 1e-15);
  const double a5[3] = {0, 0.6, 0}, b5[3] = {3, 0.6, 0}; // chord 2·0.8, half inside
  EXPECT_NEAR(segment_fraction_in_sphere(a5, b5, c, 1.0), 0.8 / 3.0, 1e-15);
}

// Uniform translation: every grain of a random bed moves at the same U. The mass-weighted
// velocity is then U at every point a grain reaches (φ > 0), to round-off: 1e-12 relative.
// The kinetic stress vanishes (to round-off of ρU², 1e-10 relative), the grain-frame velocity
// is U - (U0, 0, 0). The bed straddles the periodic faces.
TEST(CoarseGrain, UniformTranslationGivesThatVelocityExactly) {
  const Material mat;
  const double d = mat.diameter;
  const Box box = test::make_box(10 * d, 4 * d, 12 * d);
  Particles p = test::random_lattice(box, 250, 5); // jittered lattice: no two grains touch
  for (std::size_t i = 0; i < p.size(); ++i) {     // shift it across the periodic faces
    p.x[i] = box.wrap(0, p.x[i] + 0.4 * d);
    p.y[i] = box.wrap(1, p.y[i] + 0.3 * d);
  }
  const double U[3] = {0.137, -0.021, 0.009};
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = U[0];
    p.vy[i] = U[1];
    p.vz[i] = U[2];
  }
  SimulationSetup s;
  s.box = box;
  s.gravity = {0, 0, 0};
  Simulation sim(s, std::move(p));
  ASSERT_EQ(sim.pair_contacts(), 0);
  FieldGridOptions o;
  o.nx = 20;
  o.ny = 6;
  o.nz = 24;
  o.far_field_vx = 0.1;
  FieldGrid grid(sim, o);
  EXPECT_EQ(grid.options().window_radius, d); // R = 0 resolves to d
  grid.sample(sim);
  grid.sample(sim);
  const FieldResults r = grid.results();
  std::size_t filled = 0;
  double rho_max = 0;
  for (std::size_t q = 0; q < r.solid_fraction.size(); ++q)
    rho_max = std::max(rho_max, r.density[q]);
  const double unorm = std::sqrt(U[0] * U[0] + U[1] * U[1] + U[2] * U[2]);
  for (std::size_t q = 0; q < r.solid_fraction.size(); ++q) {
    if (!(r.solid_fraction[q] > 0))
      continue;
    ++filled;
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(r.velocity[3 * q + k], U[k], 1e-12 * unorm) << "point " << q;
      ASSERT_NEAR(r.velocity_grain_frame[3 * q + k], U[k] - (k == 0 ? 0.1 : 0.0), 1e-12 * unorm);
    }
    // Kinetic stress: ρU² - ρU² (no contacts: grains of the jittered lattice do not touch).
    for (int k = 0; k < 6; ++k)
      ASSERT_NEAR(r.stress[6 * q + k], 0.0, 1e-10 * rho_max * unorm * unorm);
  }
  EXPECT_GT(filled, r.solid_fraction.size() / 3);
  EXPECT_EQ(r.samples, 2);
}

// Simple cubic lattice of touching grains (spacing d): φ = π/6 on average. Pointwise, the
// window of radius R cuts grains and φ(x) oscillates about π/6 with an amplitude that decays
// with R: measured worst over 3000 random points (lens volumes, independent script) 15 % at
// R = d, 4.3 % at 2 d, 1.6 % at 3 d, 0.88 % at 4 d, 0.63 % at 5 d. R = 5 d with a 1 %
// tolerance is the honest pairing; R = d is reported only. Points are checked where the window
// lies inside the lattice (|z - edges| >= R); the grid is incommensurate with the lattice.
TEST(CoarseGrain, SolidFractionOfASimpleCubicLatticeIsPiOverSix) {
  const double d = 1.5e-3;
  const int n = 12, nzl = 24;
  const Box box = test::make_box(n * d, n * d, nzl * d);
  const double off[3] = {0.31 * d, 0.77 * d, 0.5 * d};
  auto run = [&](double R, double &worst, double &mean) {
    FieldGridOptions o;
    o.nx = 17;
    o.ny = 13;
    o.nz = 41;
    o.window_radius = R;
    FieldGrid g(box, o);
    const double v[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < nzl; ++k) {
          const double x[3] = {off[0] + i * d, off[1] + j * d, off[2] + k * d};
          g.add_grain(x, v, 0.5 * d, 1.0);
        }
    g.end_sample();
    const FieldResults r = g.results();
    worst = 0;
    mean = 0;
    int count = 0;
    for (int c = 0; c < r.nz; ++c) {
      if (r.z[c] < R || r.z[c] > nzl * d - R)
        continue;
      for (int b = 0; b < r.ny; ++b)
        for (int a = 0; a < r.nx; ++a) {
          const double phi = r.solid_fraction[r.index(a, b, c)];
          worst = std::max(worst, std::fabs(phi / (kPi / 6) - 1));
          mean += phi;
          ++count;
        }
    }
    mean /= count;
  };
  double worst5, mean5, worst1, mean1;
  run(5 * d, worst5, mean5);
  run(1 * d, worst1, mean1);
  std::printf("[ coarse ] simple cubic: R = 5 d worst |phi/(pi/6) - 1| = %.4f (mean phi %.5f); "
              "R = d worst %.4f (mean %.5f); pi/6 = %.5f\n",
              worst5, mean5, worst1, mean1, kPi / 6);
  EXPECT_LT(worst5, 0.01);
  EXPECT_NEAR(mean1, kPi / 6, 0.01 * kPi / 6); // the mean over the grid, even at R = d
}

// One contact: the space integral of its stress (sum over a fine grid times the cell volume)
// is f ⊗ l. The integrand (the chord of the segment in the window around each point) is
// continuous with kinks, so a grid of spacing R/8 gives it to about 0.1 %; 1 % is checked. A
// force oblique to the branch checks the index order (row = force component). The segment
// crosses the periodic x face.
TEST(CoarseGrain, SingleContactStressIntegratesToForceTimesBranch) {
  const double d = 1.5e-3;
  const Box box = test::make_box(8 * d, 8 * d, 8 * d);
  FieldGridOptions o;
  o.nx = o.ny = o.nz = 64;
  o.window_radius = d;
  FieldGrid g(box, o);
  const double from[3] = {0.2 * d, 3.1 * d, 4.2 * d};
  const double l[3] = {0.8 * d, 0.3 * d, -0.45 * d}; // x_i - x_j: j across the x = 0 face
  const double f[3] = {2.0, -0.4, 0.7};
  g.add_contact(from, l, f);
  g.end_sample();
  const FieldResults r = g.results();
  const double cell = box.length(0) * box.length(1) * box.length(2) / (64.0 * 64 * 64);
  double I[9] = {0};
  for (std::size_t q = 0; q < r.pressure.size(); ++q)
    for (int k = 0; k < 9; ++k)
      I[k] += r.stress_tensor[9 * q + k] * cell;
  double scale = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      scale = std::max(scale, std::fabs(f[a] * l[b]));
  double worst = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      EXPECT_NEAR(I[3 * a + b], f[a] * l[b], 0.01 * scale) << a << b;
      worst = std::max(worst, std::fabs(I[3 * a + b] - f[a] * l[b]) / scale);
    }
  std::printf("[ coarse ] single contact: worst |integral - f l| = %.2e of max |f l|\n", worst);
}

// The same through the engine, with the signs: two grains squeezed together (no gravity) and
// one grain pressed into the bottom wall. A compressive contact must give ∫ P dV > 0, and the
// integral is the engine's f ⊗ l (pair: force on i and x_i - x_j; wall: the wall's force on
// the grain and the grain centre minus the contact point on the wall). 1 % as above.
TEST(CoarseGrain, EngineContactsGivePositivePressureAndIntegrateToForceTimesBranch) {
  const Material mat;
  const double d = mat.diameter;
  SimulationSetup s;
  s.box = test::make_box(8 * d, 8 * d, 8 * d);
  s.gravity = {0, 0, 0};
  s.walls = {PlaneWall{2 * d, true}}; // raised so that every window the contact reaches is
                                      // centred inside the box (the integral is over the box)
  Particles p;
  const double u[3] = {0.6, 0.0, 0.8}; // branch direction
  const double sep = 0.99 * d;
  test::add_grain(p, 1, {0.3 * d, 4 * d, 4 * d});
  test::add_grain(p, 2, {s.box.wrap(0, 0.3 * d - sep * u[0]), 4 * d, 4 * d - sep * u[2]});
  test::add_grain(p, 3, {5 * d, 2 * d, 2.49 * d}); // 2 % of d into the bottom
  Simulation sim(s, std::move(p));
  ASSERT_EQ(sim.pair_contacts(), 1);
  ASSERT_EQ(sim.wall_contacts(0), 1);
  FieldGridOptions o;
  o.nx = o.ny = o.nz = 64;
  FieldGrid g(sim, o);
  g.sample(sim);
  const FieldResults r = g.results();
  const double cell = std::pow(8 * d, 3) / (64.0 * 64 * 64);
  // Expected: Σ f ⊗ l over the pair and the wall contact.
  double ref[9] = {0};
  sim.for_each_pair_contact([&](std::size_t, std::size_t, const double *l, const double *f) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        ref[3 * a + b] += f[a] * l[b];
  });
  const Particles &pp = sim.particles();
  sim.for_each_body_contact(0, [&](std::size_t i, const double *f) {
    const double l[3] = {0, 0, pp.z[i] - 2 * d};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        ref[3 * a + b] += f[a] * l[b];
  });
  double I[9] = {0}, Ip = 0;
  for (std::size_t q = 0; q < r.pressure.size(); ++q) {
    for (int k = 0; k < 9; ++k)
      I[k] += r.stress_tensor[9 * q + k] * cell;
    Ip += r.pressure[q] * cell;
  }
  const double scale = *std::max_element(ref, ref + 9);
  for (int k = 0; k < 9; ++k)
    EXPECT_NEAR(I[k], ref[k], 0.01 * scale) << k;
  EXPECT_GT(ref[0] + ref[4] + ref[8], 0.0) << "a compressive contact has f.l > 0";
  EXPECT_NEAR(Ip, (ref[0] + ref[4] + ref[8]) / 3, 0.01 * scale);
  EXPECT_GT(ref[8], 0.0) << "the wall contact carries compression along z";
}

// sample() shares the grid's z layers out among the threads: each point gets its terms in the
// same order on any thread count, so the sums must be the same to the bit (1 thread is the
// serial order). And none is lost: the density integrates to the grains' total mass (every
// window lies inside the box; 2e-4 for the quadrature on a grid of 0.37 d, 2e-5 here, while
// one layer of 32 left out loses a few per cent).
TEST(CoarseGrain, SampleGivesTheSameSumsOnAnyThreadCount) {
  const Material mat;
  const double d = mat.diameter, a = 0.99 * d; // a lattice with 1 % overlaps
  SimulationSetup s;
  s.box = test::make_box(6 * a, 6 * a, 12 * d);
  s.gravity = {0, 0, 0};
  s.walls = {PlaneWall{2 * d, true}};
  Particles p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::int64_t id = 1;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i)
        test::add_grain(p, id++, {(i + 0.5) * a, (j + 0.5) * a, 2.495 * d + k * a},
                        {0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)},
                        {5 * u(rng), 5 * u(rng), 5 * u(rng)});
  Simulation sim(s, std::move(p));
  ASSERT_GT(sim.pair_contacts(), 500);
  ASSERT_GT(sim.wall_contacts(0), 30);
  FieldGridOptions o;
  o.nx = o.ny = 16;
  o.nz = 32;
  const int threads_before = omp_get_max_threads();
  std::vector<std::vector<double>> sums;
  for (int t : {1, 2, 3}) {
    omp_set_num_threads(t);
    FieldGrid g(sim, o);
    g.sample(sim);
    sums.push_back(g.sums());
    const FieldResults r = g.results();
    const double cell = s.box.length(0) * s.box.length(1) * s.box.length(2) / (16.0 * 16 * 32);
    double mass = 0;
    for (const double rho : r.density)
      mass += rho * cell;
    const Particles &pp = sim.particles();
    double total = 0;
    for (std::size_t i = 0; i < pp.size(); ++i)
      total += 1.0 / pp.inv_mass[i];
    EXPECT_NEAR(mass, total, 2e-4 * total) << t << " threads";
  }
  omp_set_num_threads(threads_before);
  ASSERT_GT(std::count_if(sums[0].begin(), sums[0].end(), [](double v) { return v != 0.0; }),
            1000);
  for (std::size_t t = 1; t < sums.size(); ++t)
    for (std::size_t k = 0; k < sums[0].size(); ++k)
      ASSERT_EQ(sums[t][k], sums[0][k]) << "entry " << k << " on " << t + 1 << " threads";
  // A step that kept no pair forces is refused before the threads (an exception cannot leave
  // them), and the sums are left as they were.
  sim.keep_pair_forces(false);
  sim.step();
  omp_set_num_threads(2);
  FieldGrid g(sim, o);
  EXPECT_THROW(g.sample(sim), std::logic_error);
  omp_set_num_threads(threads_before);
  EXPECT_EQ(g.samples(), 0);
  EXPECT_TRUE(std::all_of(g.sums().begin(), g.sums().end(), [](double v) { return v == 0.0; }));
}

// fields.h5 + fields.xdmf: datasets with the documented shapes and values, an XDMF that names
// them, no temporary left behind.
TEST(CoarseGrain, WritesHdf5AndXdmf) {
  const double d = 1.5e-3;
  const Box box = test::make_box(6 * d, 3 * d, 5 * d);
  FieldGridOptions o;
  o.nx = 6;
  o.ny = 3;
  o.nz = 5;
  o.window_radius = d;
  o.far_field_vx = 0.05;
  FieldGrid g(box, o);
  const double x[3] = {2 * d, 1.5 * d, 2.5 * d}, v[3] = {0.1, 0, 0};
  g.add_grain(x, v, 0.5 * d, 1e-5);
  g.end_sample();
  const auto dir =
      std::filesystem::temp_directory_path() / ("granlift_fields_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  g.write(dir / "fields.h5");
  ASSERT_TRUE(std::filesystem::exists(dir / "fields.h5"));
  ASSERT_TRUE(std::filesystem::exists(dir / "fields.xdmf"));
  for (const auto &e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(temporary_target(e.path().filename()), std::nullopt) << e.path();
  const FieldResults r = g.results();

  const hid_t f = H5Fopen((dir / "fields.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto dims_of = [&](const char *name) {
    const hid_t set = H5Dopen2(f, name, H5P_DEFAULT);
    EXPECT_GE(set, 0) << name;
    const hid_t space = H5Dget_space(set);
    hsize_t dims[8];
    const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
    H5Sclose(space);
    H5Dclose(set);
    return std::vector<hsize_t>(dims, dims + rank);
  };
  EXPECT_EQ(dims_of("solid_fraction"), (std::vector<hsize_t>{5, 3, 6}));
  EXPECT_EQ(dims_of("pressure"), (std::vector<hsize_t>{5, 3, 6}));
  EXPECT_EQ(dims_of("velocity"), (std::vector<hsize_t>{5, 3, 6, 3}));
  EXPECT_EQ(dims_of("velocity_grain_frame"), (std::vector<hsize_t>{5, 3, 6, 3}));
  EXPECT_EQ(dims_of("stress"), (std::vector<hsize_t>{5, 3, 6, 6}));
  EXPECT_EQ(dims_of("x"), (std::vector<hsize_t>{6}));
  EXPECT_EQ(dims_of("z"), (std::vector<hsize_t>{5}));
  std::vector<double> phi(90), vel(270);
  const hid_t s1 = H5Dopen2(f, "solid_fraction", H5P_DEFAULT);
  H5Dread(s1, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, phi.data());
  H5Dclose(s1);
  const hid_t s2 = H5Dopen2(f, "velocity_grain_frame", H5P_DEFAULT);
  H5Dread(s2, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, vel.data());
  H5Dclose(s2);
  double samples = 0;
  const hid_t at = H5Aopen(f, "samples", H5P_DEFAULT);
  H5Aread(at, H5T_NATIVE_DOUBLE, &samples);
  H5Aclose(at);
  H5Fclose(f);
  EXPECT_EQ(samples, 1.0);
  EXPECT_EQ(phi, r.solid_fraction);
  // x fastest: the point (a, b, c) = (1, 1, 2) is the cell centre (1.5 d, 1.5 d, 2.5 d).
  EXPECT_EQ(phi[r.index(1, 1, 2)], r.solid_fraction[(2 * 3 + 1) * 6 + 1]);
  EXPECT_NEAR(r.x[1], 1.5 * d, 1e-18);
  EXPECT_GT(phi[r.index(1, 1, 2)], 0.0);
  EXPECT_NEAR(vel[3 * r.index(1, 1, 2)], 0.1 - 0.05, 1e-15);

  std::ifstream in(dir / "fields.xdmf");
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  for (const char *needle :
       {"TopologyType=\"3DRectMesh\" Dimensions=\"5 3 6\"", "GeometryType=\"VXVYVZ\"",
        "fields.h5:/x", "fields.h5:/solid_fraction", "fields.h5:/velocity_grain_frame",
        "Dimensions=\"5 3 6 3\"", "fields.h5:/stress", "Name=\"stress_zz\"", "fields.h5:/pressure",
        "</Xdmf>"})
    EXPECT_NE(xml.find(needle), std::string::npos) << needle;
  std::filesystem::remove_all(dir);
}

TEST(CoarseGrain, RefusesBadOptions) {
  const Box box = test::make_box(0.01, 0.01, 0.01);
  FieldGridOptions o;
  o.window_radius = 0;
  EXPECT_THROW(FieldGrid(box, o), std::invalid_argument);
  o.window_radius = 1e-3;
  o.nx = 0;
  EXPECT_THROW(FieldGrid(box, o), std::invalid_argument);
}

} // namespace
} // namespace granlift
