// The pair pass compiled for x86-64-v4 with 512-bit vectors (CMake sets the flags on this file
// only); pair_forces.cpp calls it when the CPU has AVX-512. Everything it uses from headers is
// always_inline, so no AVX-512 copy of a shared inline function can reach the baseline code.
#include "granlift/forces/pair_forces_kernel.hpp"

namespace granlift::detail {

std::int64_t pair_forces_avx512(const Particles &p, PairList &list, const UniformCoefficients &c,
                                double dt) {
  return pair_forces_parallel(p, list, c, dt);
}
std::int64_t pair_forces_avx512(const Particles &p, PairList &list, const SpeciesCoefficients &c,
                                double dt) {
  return pair_forces_parallel(p, list, c, dt);
}
std::int64_t pair_forces_avx512(const Particles &p, PairList &list,
                                const PairwiseCoefficients &c, double dt) {
  return pair_forces_parallel(p, list, c, dt);
}

} // namespace granlift::detail
