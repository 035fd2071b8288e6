#pragma once
// The number types the contact law is written over: `double` (one contact) and, in the AVX-512
// build of the pair pass, an xsimd batch of eight doubles (one contact per lane). The law uses
// only what is here and the arithmetic operators, each one IEEE operation per lane
// (-ffp-contract=off: no FMA), so every lane gives the bits of the double.
//
// A branch of the law is a select: `select(m, a, b)` is `m ? a : b` per lane, with `m` what a
// comparison of T gives (bool, or the batch's mask); both sides are computed. `any(m)` lets a
// block that changes nothing where m is false be skipped.
//
// Everything is always_inline: the baseline code and the AVX-512 file include this header, and
// no out-of-line copy compiled for AVX-512 may be linked into the baseline code. Only the
// AVX-512 file sees xsimd.
#include <cmath>

#if defined(__AVX512F__)
#include <xsimd/xsimd.hpp>
#endif

namespace granlift {

// x, y, z of a vector, each of type T.
template <class T> struct Lane3 {
  T x, y, z;
};

// (a.x b.x + a.y b.y) + a.z b.z.
template <class T>
[[gnu::always_inline]] inline T dot(const Lane3<T> &a, const Lane3<T> &b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

template <class T>
[[gnu::always_inline]] inline Lane3<T> cross(const Lane3<T> &a, const Lane3<T> &b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

namespace lanes {

[[gnu::always_inline]] inline double sqrt(double a) { return std::sqrt(a); }
[[gnu::always_inline]] inline double abs(double a) { return std::fabs(a); }
// -a, the sign bit flipped.
[[gnu::always_inline]] inline double neg(double a) { return -a; }
[[gnu::always_inline]] inline double select(bool m, double a, double b) { return m ? a : b; }
[[gnu::always_inline]] inline bool any(bool m) { return m; }

#if defined(__AVX512F__)
using Batch8 = xsimd::batch<double, xsimd::avx512f>;
using Mask8 = Batch8::batch_bool_type;

[[gnu::always_inline]] inline Batch8 sqrt(const Batch8 &a) { return xsimd::sqrt(a); }
[[gnu::always_inline]] inline Batch8 abs(const Batch8 &a) { return xsimd::abs(a); }
// Not the batch's unary minus, which is 0 - a: +0 for a = +0 where the double gives -0.
[[gnu::always_inline]] inline Batch8 neg(const Batch8 &a) { return a ^ Batch8(-0.0); }
[[gnu::always_inline]] inline Batch8 select(const Mask8 &m, const Batch8 &a, const Batch8 &b) {
  return xsimd::select(m, a, b);
}
[[gnu::always_inline]] inline bool any(const Mask8 &m) { return xsimd::any(m); }
#endif

} // namespace lanes

// select per component.
template <class M, class T>
[[gnu::always_inline]] inline Lane3<T> select3(const M &m, const Lane3<T> &a, const Lane3<T> &b) {
  return {lanes::select(m, a.x, b.x), lanes::select(m, a.y, b.y), lanes::select(m, a.z, b.z)};
}

} // namespace granlift
