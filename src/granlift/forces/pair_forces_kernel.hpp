#pragma once
// The parallel pair pass, instantiated once per instruction set (pair_forces.cpp for the
// baseline, pair_forces_avx512.cpp compiled for x86-64-v4). Include only from those files.
#include <algorithm>

#include "granlift/forces/contact_forces.hpp"

namespace granlift::detail {

inline constexpr std::size_t kPairChunk = 2048;

template <class Coef>
[[gnu::always_inline]] inline std::int64_t pair_forces_parallel(const Particles &p,
                                                                PairList &list, const Coef &c,
                                                                double dt) {
  const std::size_t np = list.size(), chunks = (np + kPairChunk - 1) / kPairChunk;
  std::int64_t contacts = 0;
#pragma omp parallel for schedule(static) reduction(+ : contacts)
  for (std::size_t k = 0; k < chunks; ++k)
    contacts +=
        compute_pair_forces(p, list, c, dt, k * kPairChunk, std::min(np, (k + 1) * kPairChunk));
  return contacts;
}

std::int64_t pair_forces_avx512(const Particles &p, PairList &list, const UniformCoefficients &c,
                                double dt);
std::int64_t pair_forces_avx512(const Particles &p, PairList &list, const SpeciesCoefficients &c,
                                double dt);
std::int64_t pair_forces_avx512(const Particles &p, PairList &list,
                                const PairwiseCoefficients &c, double dt);

} // namespace granlift::detail
