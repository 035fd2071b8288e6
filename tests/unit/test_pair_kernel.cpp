// The AVX-512 build of the pair pass gives the same bits as the baseline build (ARCHITECTURE.md,
// "Determinism"): same IEEE operations lane by lane, no FMA contraction.
#include <gtest/gtest.h>

#include <random>

#include "granlift/forces/pair_forces_kernel.hpp"
#include "granlift/neighbor/cell_list.hpp"

namespace granlift {
namespace {

TEST(PairKernel, DispatchedBuildMatchesBaselineBitwise) {
  if (!pair_forces_use_avx512()) GTEST_SKIP() << "no AVX-512 on this machine: one build only";
  // A dense random cloud with random velocities and spins and non-zero springs.
  Box box;
  for (int a = 0; a < 3; ++a) box.hi[a] = 0.012;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(0.0, 0.012), vel(-0.1, 0.1), spin(-50, 50);
  Particles p;
  for (int k = 0; k < 1500; ++k) {
    const double x[3] = {pos(rng), pos(rng), pos(rng)}, v[3] = {vel(rng), vel(rng), vel(rng)},
                 w[3] = {spin(rng), spin(rng), spin(rng)};
    p.push_back(k, x, v, w, 1.5e-3, 2500);
  }
  const Material mat;
  const SpeciesTable table = assign_species(p, mat);
  const CellGrid grid = CellGrid::make(box, 1.65e-3);
  CellList cells;
  cells.build(grid, p.x.data(), p.y.data(), p.z.data(), p.size());
  PairList base;
  base.build(box, grid, cells, p.x.data(), p.y.data(), p.z.data(), p.radius.data(), p.size(),
             1.5e-4);
  std::uniform_real_distribution<double> spring(-2e-5, 2e-5);
  for (std::size_t q = 0; q < base.size(); ++q)
    base.hx[q] = spring(rng), base.hy[q] = spring(rng), base.hz[q] = spring(rng);
  PairList fast = base;
  const UniformCoefficients coef{table.grain[0], table.wall[0]};
  std::int64_t touching = 0;
  for (int step = 0; step < 3; ++step) {
    touching = detail::pair_forces_parallel(p, base, coef, 1e-5);
    EXPECT_EQ(pair_forces(p, fast, coef, 1e-5), touching);
  }
  ASSERT_GT(touching, 1000);
  for (std::size_t q = 0; q < base.size(); ++q) {
    for (auto member : {&PairList::fx, &PairList::fy, &PairList::fz, &PairList::cx, &PairList::cy,
                        &PairList::cz, &PairList::hx, &PairList::hy, &PairList::hz})
      ASSERT_EQ((base.*member)[q], (fast.*member)[q]) << "pair " << q;
  }
}

} // namespace
} // namespace granlift
