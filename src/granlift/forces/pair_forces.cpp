#include "granlift/forces/pair_forces_kernel.hpp"

namespace granlift {

namespace {
#if defined(GRANLIFT_AVX512_KERNEL)
// Both paths give the same bits (-ffp-contract=off, IEEE sqrt and division in every lane).
const bool kUseAvx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
                        __builtin_cpu_supports("avx512cd");
#else
constexpr bool kUseAvx512 = false;
#endif

template <class Coef>
std::int64_t dispatch(Particles &p, PairList &list, const Coef &c, double dt, ForceScratch &scratch,
                      const BlockHooks &hooks) {
#if defined(GRANLIFT_AVX512_KERNEL)
  if (kUseAvx512)
    return detail::pair_forces_avx512(p, list, c, dt, scratch, hooks);
#endif
  return detail::pair_forces_baseline(p, list, c, dt, scratch.load, hooks);
}
} // namespace

bool pair_forces_use_avx512() { return kUseAvx512; }

std::int64_t pair_forces(Particles &p, PairList &list, const UniformCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks) {
  return dispatch(p, list, c, dt, scratch, hooks);
}
std::int64_t pair_forces(Particles &p, PairList &list, const SpeciesCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks) {
  return dispatch(p, list, c, dt, scratch, hooks);
}
std::int64_t pair_forces(Particles &p, PairList &list, const PairwiseCoefficients &c, double dt,
                         ForceScratch &scratch, const BlockHooks &hooks) {
  return dispatch(p, list, c, dt, scratch, hooks);
}

} // namespace granlift
