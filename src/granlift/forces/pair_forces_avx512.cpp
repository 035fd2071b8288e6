// The pair pass compiled for x86-64-v4 (CMake sets the flags on this file only); pair_forces.cpp
// calls it when the CPU has AVX-512. Everything it uses from headers is always_inline, so no
// AVX-512 copy of a shared inline function can reach the baseline code.
//
// For one or a few grain kinds the pairs go eight per iteration through grain_pair
// (forces/contact_forces.hpp), the law of the baseline loop, instantiated for an xsimd batch of
// eight doubles (contact/lanes.hpp): the same operations in the same order, each an IEEE
// operation per lane (no FMA: -ffp-contract=off), so both builds give the same bits
// (tests/unit/test_pair_kernel.cpp). This file gathers the lanes' inputs (the compiler's own
// vectorisation of the generic loop spilled most of its registers to the stack), prefetches
// the list, and adds each piece's pairs to both grains a whole cache line at a time
// (add_pair_records).
// GCC 12 warns about its own _mm512_undefined_* placeholders inside the intrinsics headers.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include "granlift/forces/pair_forces_kernel.hpp"

namespace granlift::detail {

namespace {

using B = lanes::Batch8;

// The coefficients of eight pairs, as hertz_mindlin reads them; with the rolling part's too.
struct Law8 {
  B kn_star, kt_star, gn_star, gt_star, mu;
};
struct RollingLaw8 : Law8 {
  B kr_star, gr_star, mu_r;
};

[[gnu::always_inline]] inline Law8 law8(const UniformCoefficients &c, std::size_t,
                                        const std::uint32_t *, const std::uint32_t *) {
  return {_mm512_set1_pd(c.grain.kn_star), _mm512_set1_pd(c.grain.kt_star),
          _mm512_set1_pd(c.grain.gn_star), _mm512_set1_pd(c.grain.gt_star),
          _mm512_set1_pd(c.grain.mu)};
}

[[gnu::always_inline]] inline RollingLaw8 rolling_law8(const UniformCoefficients &c, std::size_t q,
                                                       const std::uint32_t *il,
                                                       const std::uint32_t *jl) {
  return {law8(c, q, il, jl), _mm512_set1_pd(c.grain.kr_star), _mm512_set1_pd(c.grain.gr_star),
          _mm512_set1_pd(c.grain.mu_r)};
}

// The coefficients of eight pairs from the species table: the first five fields of each
// ContactCoefficients, and with `Rolling` the rolling three.
template <bool Rolling>
[[gnu::always_inline]] inline std::conditional_t<Rolling, RollingLaw8, Law8>
species_law8(const SpeciesCoefficients &c, std::size_t q, const std::uint32_t *il,
             const std::uint32_t *jl) {
  constexpr int kStride = sizeof(ContactCoefficients) / sizeof(double);
  static_assert(sizeof(ContactCoefficients) == kStride * sizeof(double));
  static_assert(offsetof(ContactCoefficients, mu) == 4 * sizeof(double) &&
                offsetof(ContactCoefficients, kr_star) == 5 * sizeof(double) &&
                offsetof(ContactCoefficients, mu_r) == 7 * sizeof(double));
  alignas(32) std::int32_t k[8];
  for (int l = 0; l < 8; ++l)
    k[l] = kStride * (int(c.species[il[q + l]]) * c.ns + int(c.species[jl[q + l]]));
  const __m256i idx = _mm256_load_si256(reinterpret_cast<const __m256i *>(k));
  const double *base = &c.grain[0].kn_star;
  // Most groups of eight pairs are of one species pair (a bed of one grain kind with a few
  // others, such as a lid): then broadcasts, not gathers (the same values).
  const bool one = _mm256_movemask_epi8(_mm256_cmpeq_epi32(idx, _mm256_set1_epi32(k[0]))) == -1;
  const auto field = [&](int f) {
    return one ? B(_mm512_set1_pd(base[k[0] + f])) : B(_mm512_i32gather_pd(idx, base + f, 8));
  };
  const Law8 law = {field(0), field(1), field(2), field(3), field(4)};
  if constexpr (Rolling)
    return {law, field(5), field(6), field(7)};
  else
    return law;
}

[[gnu::always_inline]] inline Law8 law8(const SpeciesCoefficients &c, std::size_t q,
                                        const std::uint32_t *il, const std::uint32_t *jl) {
  return species_law8<false>(c, q, il, jl);
}

[[gnu::always_inline]] inline RollingLaw8 rolling_law8(const SpeciesCoefficients &c, std::size_t q,
                                                       const std::uint32_t *il,
                                                       const std::uint32_t *jl) {
  return species_law8<true>(c, q, il, jl);
}

// The coefficients of eight pairs of a polydisperse bed, from their grains' radii and masses:
// grain_pair_coefficients on lanes, the bits of PairwiseCoefficients::pair in each.
template <bool Rolling>
[[gnu::always_inline]] inline std::conditional_t<Rolling, RollingLaw8, Law8>
pairwise_law8(const PairwiseCoefficients &c, std::size_t q, const std::uint32_t *il,
              const std::uint32_t *jl) {
  const __m256i vi = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(il + q));
  const __m256i vj = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(jl + q));
  const auto gather = [](__m256i idx, const double *a) { return B(_mm512_i32gather_pd(idx, a, 8)); };
  const CoefficientsOf<B> k =
      grain_pair_coefficients(c.law, gather(vi, c.radius), gather(vj, c.radius),
                              gather(vi, c.inv_mass), gather(vj, c.inv_mass));
  const Law8 law = {k.kn_star, k.kt_star, k.gn_star, k.gt_star, k.mu};
  if constexpr (Rolling)
    return {law, k.kr_star, k.gr_star, k.mu_r};
  else
    return law;
}

[[gnu::always_inline]] inline Law8 law8(const PairwiseCoefficients &c, std::size_t q,
                                        const std::uint32_t *il, const std::uint32_t *jl) {
  return pairwise_law8<false>(c, q, il, jl);
}

[[gnu::always_inline]] inline RollingLaw8 rolling_law8(const PairwiseCoefficients &c,
                                                       std::size_t q, const std::uint32_t *il,
                                                       const std::uint32_t *jl) {
  return pairwise_law8<true>(c, q, il, jl);
}

[[gnu::always_inline]] inline __m512d add(__m512d a, __m512d b) { return _mm512_add_pd(a, b); }
[[gnu::always_inline]] inline __m512d mul(__m512d a, __m512d b) { return _mm512_mul_pd(a, b); }

// Eight records (a0[l], .., a5[l], 0, 0), l = 0..7, from six vectors of eight lanes.
[[gnu::always_inline]] inline void transpose6(__m512d a0, __m512d a1, __m512d a2, __m512d a3,
                                              __m512d a4, __m512d a5, GrainLoad *out) {
  const __m512d z = _mm512_setzero_pd();
  const __m512d t0 = _mm512_unpacklo_pd(a0, a1), t1 = _mm512_unpackhi_pd(a0, a1);
  const __m512d t2 = _mm512_unpacklo_pd(a2, a3), t3 = _mm512_unpackhi_pd(a2, a3);
  const __m512d t4 = _mm512_unpacklo_pd(a4, a5), t5 = _mm512_unpackhi_pd(a4, a5);
  const __m512d u0 = _mm512_shuffle_f64x2(t0, t2, 0x88), u1 = _mm512_shuffle_f64x2(t0, t2, 0xdd);
  const __m512d u2 = _mm512_shuffle_f64x2(t1, t3, 0x88), u3 = _mm512_shuffle_f64x2(t1, t3, 0xdd);
  const __m512d u4 = _mm512_shuffle_f64x2(t4, z, 0x88), u5 = _mm512_shuffle_f64x2(t4, z, 0xdd);
  const __m512d u6 = _mm512_shuffle_f64x2(t5, z, 0x88), u7 = _mm512_shuffle_f64x2(t5, z, 0xdd);
  double *o = out[0].f;
  _mm512_store_pd(o + 0, _mm512_shuffle_f64x2(u0, u4, 0x88));
  _mm512_store_pd(o + 8, _mm512_shuffle_f64x2(u2, u6, 0x88));
  _mm512_store_pd(o + 16, _mm512_shuffle_f64x2(u1, u5, 0x88));
  _mm512_store_pd(o + 24, _mm512_shuffle_f64x2(u3, u7, 0x88));
  _mm512_store_pd(o + 32, _mm512_shuffle_f64x2(u0, u4, 0xdd));
  _mm512_store_pd(o + 40, _mm512_shuffle_f64x2(u2, u6, 0xdd));
  _mm512_store_pd(o + 48, _mm512_shuffle_f64x2(u1, u5, 0xdd));
  _mm512_store_pd(o + 56, _mm512_shuffle_f64x2(u3, u7, 0xdd));
}

// The grain arrays the law reads, once per range.
struct GrainArrays {
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *rad;
  std::uint32_t n;
  explicit GrainArrays(const Particles &p)
      : x(p.x.data()), y(p.y.data()), z(p.z.data()), vx(p.vx.data()), vy(p.vy.data()),
        vz(p.vz.data()), wx(p.wx.data()), wy(p.wy.data()), wz(p.wz.data()),
        rad(p.radius.data()), n(std::uint32_t(p.size())) {}
};

// The nine periodic shifts as a 16-entry permutation table, and the shift of eight pairs from
// their image codes.
struct ShiftTable8 {
  __m512d x_lo, y_lo, x_hi, y_hi;
  explicit ShiftTable8(const PairTopology &topo)
      : x_lo(_mm512_loadu_pd(topo.shift_x)), y_lo(_mm512_loadu_pd(topo.shift_y)),
        x_hi(_mm512_set_pd(0, 0, 0, 0, 0, 0, 0, topo.shift_x[8])),
        y_hi(_mm512_set_pd(0, 0, 0, 0, 0, 0, 0, topo.shift_y[8])) {}
  [[gnu::always_inline]] B x(__m512i code) const {
    return B(_mm512_permutex2var_pd(x_lo, code, x_hi));
  }
  [[gnu::always_inline]] B y(__m512i code) const {
    return B(_mm512_permutex2var_pd(y_lo, code, y_hi));
  }
};

// Grains i and j of pairs q .. q+7 as lanes. The list is sorted by i: the eight pairs almost
// always belong to rows i0 .. i0+7, whose data is then one contiguous load and a permutation
// instead of a gather. The j side: scalar loads into the lanes (faster here than the gather
// instruction).
struct PairLanes8 {
  __m256i vi;
  __m512i code, lane;
  std::uint32_t i0;
  bool near;
  __mmask8 in_store;
  alignas(32) std::uint32_t jj[8];

  [[gnu::always_inline]] PairLanes8(const PairTopology &topo, std::uint32_t n, std::size_t q)
      : vi(_mm256_loadu_si256(reinterpret_cast<const __m256i *>(topo.i.data() + q))),
        code(_mm512_cvtepu8_epi64(
            _mm_loadl_epi64(reinterpret_cast<const __m128i *>(topo.image.data() + q)))),
        i0(topo.i[q]), near(topo.i[q + 7] - i0 < 8),
        in_store(n - i0 >= 8 ? __mmask8(0xff) : __mmask8((1u << (n - i0)) - 1)) {
    lane = _mm512_cvtepu32_epi64(_mm256_sub_epi32(vi, _mm256_set1_epi32(int(i0))));
    _mm256_store_si256(reinterpret_cast<__m256i *>(jj),
                       _mm256_loadu_si256(reinterpret_cast<const __m256i *>(topo.j.data() + q)));
  }
  [[gnu::always_inline]] B i(const double *a) const {
    return B(near ? _mm512_permutexvar_pd(lane, _mm512_maskz_loadu_pd(in_store, a + i0))
                  : _mm512_i32gather_pd(vi, a, 8));
  }
  [[gnu::always_inline]] B j(const double *a) const {
    return B(_mm512_set_pd(a[jj[7]], a[jj[6]], a[jj[5]], a[jj[4]], a[jj[3]], a[jj[2]], a[jj[1]],
                           a[jj[0]]));
  }
  // x_i - x_j + the periodic shift of each pair.
  [[gnu::always_inline]] Lane3<B> separation(const GrainArrays &g, const ShiftTable8 &shift) const {
    return {i(g.x) - j(g.x) + shift.x(code), i(g.y) - j(g.y) + shift.y(code), i(g.z) - j(g.z)};
  }
  // The law's input for touching lanes: the separation, radii, relative velocity and spins.
  [[gnu::always_inline]] GrainPair<B> pair(const GrainArrays &g, const Lane3<B> &d, B ri,
                                           B rj) const {
    return {d,
            ri,
            rj,
            {i(g.vx) - j(g.vx), i(g.vy) - j(g.vy), i(g.vz) - j(g.vz)},
            {i(g.wx), i(g.wy), i(g.wz)},
            {j(g.wx), j(g.wy), j(g.wz)}};
  }
};

// How far ahead the pair loop fetches each of the list's streams (i, j, image, spring): once
// the list outgrows the caches, the hardware prefetcher alone leaves the loop waiting on
// memory (docs/performance.md, "Scaling in N").
inline constexpr std::size_t kPrefetchBytes = 512;

// Fetch a[q + kPrefetchBytes / sizeof(T)] (at most a[last]) into L1.
template <class T>
[[gnu::always_inline]] inline void prefetch_ahead(const T *a, std::size_t q, std::size_t last) {
  _mm_prefetch(reinterpret_cast<const char *>(a + std::min(q + kPrefetchBytes / sizeof(T), last)),
               _MM_HINT_T0);
}

[[gnu::always_inline]] inline void prefetch_pair_streams(const PairList &list, std::size_t q,
                                                         std::size_t last) {
  prefetch_ahead(list.contacts.hx.data(), q, last);
  prefetch_ahead(list.contacts.hy.data(), q, last);
  prefetch_ahead(list.contacts.hz.data(), q, last);
  prefetch_ahead(list.topo.i.data(), q, last);
  prefetch_ahead(list.topo.j.data(), q, last);
  prefetch_ahead(list.topo.image.data(), q, last);
}

[[gnu::always_inline]] inline void store8(const Lane3<B> &v, double *x, double *y, double *z,
                                          std::size_t q) {
  v.x.store_unaligned(x + q);
  v.y.store_unaligned(y + q);
  v.z.store_unaligned(z + q);
}

// Eight pairs none of which touches: springs, outputs and records are zero.
template <bool Rolling>
[[gnu::always_inline]] inline void store_apart8(ContactState &c, std::size_t q, GrainLoad *rec,
                                                bool keep_forces) {
  const Lane3<B> zero = {B(0.0), B(0.0), B(0.0)};
  store8(zero, c.hx.data(), c.hy.data(), c.hz.data(), q);
  if constexpr (Rolling) {
    store8(zero, c.ux.data(), c.uy.data(), c.uz.data(), q);
    store8(zero, c.mr_x.data(), c.mr_y.data(), c.mr_z.data(), q);
  }
  if (keep_forces) {
    store8(zero, c.fx.data(), c.fy.data(), c.fz.data(), q);
    store8(zero, c.nft_x.data(), c.nft_y.data(), c.nft_z.data(), q);
  }
  for (std::size_t l = 0; l < 8; ++l)
    _mm512_store_pd(rec[l].f, _mm512_setzero_pd());
}

// Pairs [q0, q1) with q1 - q0 a multiple of 8; returns how many touch. The force on i and
// n x Ft of pair q go to rec[q - q0] as one record, and with `keep_forces` to the pair list as
// well; with `Rolling` the rolling springs and torques go to the list (add_pair_records reads
// the torques there). The law itself is grain_pair (forces/contact_forces.hpp), on eight lanes.
template <bool Rolling, class Coef>
std::int64_t contact_law8(const Particles &p, PairList &list, const Coef &coef, double dt,
                          std::size_t q0, std::size_t q1, GrainLoad *rec, bool keep_forces) {
  const GrainArrays g(p);
  const ShiftTable8 shift(list.topo);
  ContactState &c = list.contacts;
  const B vdt(dt);
  const std::size_t last = list.size() - 1;
  std::int64_t contacts = 0;
  for (std::size_t q = q0; q < q1; q += 8) {
    prefetch_pair_streams(list, q, last);
    const PairLanes8 at(list.topo, g.n, q);
    const Lane3<B> d = at.separation(g, shift);
    const B ri = at.i(g.rad), rj = at.j(g.rad);
    const lanes::Mask8 touch = pair_touch(d, ri, rj);
    contacts += __builtin_popcount(unsigned(__mmask8(touch)));
    if (!lanes::any(touch)) {
      store_apart8<Rolling>(c, q, rec + (q - q0), keep_forces);
      continue;
    }
    Lane3<B> s = {B::load_unaligned(c.hx.data() + q), B::load_unaligned(c.hy.data() + q),
                  B::load_unaligned(c.hz.data() + q)};
    PairForce<B> f;
    if constexpr (Rolling) {
      Lane3<B> u = {B::load_unaligned(c.ux.data() + q), B::load_unaligned(c.uy.data() + q),
                    B::load_unaligned(c.uz.data() + q)};
      f = grain_pair(rolling_law8(coef, q, list.topo.i.data(), list.topo.j.data()), touch,
                     at.pair(g, d, ri, rj), s, vdt, coef.linear, &u);
      store8(u, c.ux.data(), c.uy.data(), c.uz.data(), q);
      store8(f.mr, c.mr_x.data(), c.mr_y.data(), c.mr_z.data(), q);
    } else {
      f = grain_pair(law8(coef, q, list.topo.i.data(), list.topo.j.data()), touch,
                     at.pair(g, d, ri, rj), s, vdt, coef.linear);
    }
    store8(s, c.hx.data(), c.hy.data(), c.hz.data(), q);
    if (keep_forces) {
      store8(f.f, c.fx.data(), c.fy.data(), c.fz.data(), q);
      store8(f.nft, c.nft_x.data(), c.nft_y.data(), c.nft_z.data(), q);
    }
    transpose6(f.f.x, f.f.y, f.f.z, f.nft.x, f.nft.y, f.nft.z, rec + (q - q0));
  }
  return contacts;
}

// add_pair_forces (pair_forces_kernel.hpp) on whole records: the same operations in the same
// order, six lanes at a time. rec[q - q0] holds pair q; with `Rolling` the rolling torques
// follow from the list, as add_pair_forces adds them, in the torque's lanes of the same
// register (masked: the other lanes keep their bits; a scalar update of a grain just stored
// as a vector would wait for the store).
template <bool Rolling>
[[gnu::always_inline]] inline void add_pair_records(GrainLoad *load, const double *rad,
                                                    PairList &list, std::size_t q0, std::size_t q1,
                                                    std::uint32_t lo, std::uint32_t hi, bool add_i,
                                                    std::uint32_t dlo, std::uint32_t dhi,
                                                    const GrainLoad *rec) {
  const std::uint32_t *jl = list.topo.j.data();
  const __m512d minus = _mm512_set1_pd(-1.0);
  constexpr __mmask8 kTorque = 0x38; // lanes 3..5
  std::size_t q = q0;
  while (q < q1) {
    const std::uint32_t i = list.topo.i[q];
    const std::size_t row_end = std::min<std::size_t>(q1, list.topo.offset[i + 1]);
    __m512d sum = _mm512_setzero_pd(), m = _mm512_setzero_pd();
    for (; q < row_end; ++q) {
      const std::uint32_t j = jl[q];
      const __m512d r = _mm512_load_pd(rec[q - q0].f);
      sum = add(sum, r);
      __m512d mr = _mm512_setzero_pd(); // the rolling torque on i in lanes 3..5
      if constexpr (Rolling) {
        mr = _mm512_set_pd(0.0, 0.0, list.contacts.mr_z[q], list.contacts.mr_y[q],
                           list.contacts.mr_x[q], 0.0, 0.0, 0.0);
        m = add(m, mr);
      }
      if (__builtin_expect(j - dlo >= dhi - dlo, 0)) {
        // A deferred pair: the list keeps its force for add_deferred_pairs.
        const GrainLoad &g = rec[q - q0];
        list.contacts.fx[q] = g.f[0], list.contacts.fy[q] = g.f[1], list.contacts.fz[q] = g.f[2];
        list.contacts.nft_x[q] = g.t[0], list.contacts.nft_y[q] = g.t[1],
        list.contacts.nft_z[q] = g.t[2];
      }
      // f_j - f and t_j + (-r_j) c: r times (-1, -1, -1, -r_j, -r_j, -r_j, -1, -1).
      // Masked, not branched: the window splits a segment's first block unpredictably.
      const __mmask8 in = j - lo < hi - lo ? __mmask8(0xff) : __mmask8(0);
      const __m512d scale = _mm512_mask_mov_pd(minus, kTorque, _mm512_set1_pd(-rad[j]));
      __m512d lj = add(_mm512_maskz_load_pd(in, load[j].f), mul(r, scale));
      if constexpr (Rolling)
        lj = _mm512_mask_sub_pd(lj, kTorque, lj, mr);
      _mm512_mask_store_pd(load[j].f, in, lj);
    }
    if (!add_i)
      continue;
    const __m512d scale = _mm512_mask_mov_pd(_mm512_set1_pd(1.0), kTorque, _mm512_set1_pd(-rad[i]));
    __m512d li = add(_mm512_load_pd(load[i].f), mul(sum, scale));
    if constexpr (Rolling)
      li = _mm512_mask_add_pd(li, kTorque, li, m);
    _mm512_store_pd(load[i].f, li);
  }
}

// Pairs [q0, q1) into the list and rec[0 .. q1-q0): whole groups of eight by the intrinsics,
// the rest by the generic loop (`Rolling`: c.rolling).
template <bool Rolling, class Coef>
std::int64_t pair_range_dispatch(const Particles &p, PairList &list, const Coef &c, double dt,
                                 std::size_t q0, std::size_t q1, GrainLoad *rec, bool keep_forces) {
  const std::size_t q8 = q0 + (q1 - q0) / 8 * 8;
  std::int64_t touching = contact_law8<Rolling>(p, list, c, dt, q0, q8, rec, keep_forces);
  touching += compute_pair_forces(p, list, c, dt, q8, q1);
  for (std::size_t q = q8; q < q1; ++q)
    rec[q - q0] = {{list.contacts.fx[q], list.contacts.fy[q], list.contacts.fz[q]},
                   {list.contacts.nft_x[q], list.contacts.nft_y[q], list.contacts.nft_z[q]},
                   {0.0, 0.0}};
  return touching;
}

template <bool Rolling, class Coef>
std::int64_t pass(Particles &p, PairList &list, const Coef &c, double dt, ForceScratch &scratch,
                  const BlockHooks &hooks) {
  std::vector<GrainLoad> &load = scratch.load;
  // A segment's first block keeps its records for own_rows (each buffer written by the thread
  // running that block, read after it by the one running the block before).
  scratch.first_block_records.resize(kMaxSegments);
  return blocked_pair_pass(
      p, list, load, hooks, Rolling,
      [&](const PairPiece &pc) {
        alignas(64) GrainLoad piece_rec[kPairPiece];
        GrainLoad *rec = piece_rec;
        if (!pc.add_i) {
          std::vector<GrainLoad> &kept = scratch.first_block_records[pc.slot];
          if (pc.q0 == pc.block_q0)
            resize_for_overwrite(kept, pc.block_q1 - pc.block_q0);
          rec = kept.data() + (pc.q0 - pc.block_q0);
        }
        const std::int64_t touching = pair_range_dispatch<Rolling>(p, list, c, dt, pc.q0, pc.q1,
                                                                   rec, scratch.keep_pair_forces);
        add_pair_records<Rolling>(load.data(), p.radius.data(), list, pc.q0, pc.q1, pc.lo, pc.hi, pc.add_i,
                         pc.dlo, pc.dhi, rec);
        return touching;
      },
      [&](const PairPiece &pc) {
        const GrainLoad *rec = scratch.first_block_records[pc.slot].data() + (pc.q0 - pc.block_q0);
        add_pair_records<Rolling>(load.data(), p.radius.data(), list, pc.q0, pc.q1, pc.lo, pc.hi,
                                  true, 0, std::uint32_t(-1), rec);
      });
}

// The pass with or without the rolling resistance's lanes (the policy's flag, once per pass).
template <class Coef>
std::int64_t pass(Particles &p, PairList &list, const Coef &c, double dt, ForceScratch &scratch,
                  const BlockHooks &hooks) {
  return c.rolling ? pass<true>(p, list, c, dt, scratch, hooks)
                   : pass<false>(p, list, c, dt, scratch, hooks);
}

} // namespace

// One range alone (for tests; the pass runs pieces).
template <class Coef>
std::int64_t range_alone(const Particles &p, PairList &list, const Coef &c, double dt,
                         std::size_t q0, std::size_t q1) {
  std::vector<GrainLoad> rec(q1 - q0);
  return c.rolling ? pair_range_dispatch<true>(p, list, c, dt, q0, q1, rec.data(), true)
                   : pair_range_dispatch<false>(p, list, c, dt, q0, q1, rec.data(), true);
}

std::int64_t pair_range_avx512(const Particles &p, PairList &list, const UniformCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1) {
  return range_alone(p, list, c, dt, q0, q1);
}
std::int64_t pair_range_avx512(const Particles &p, PairList &list, const SpeciesCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1) {
  return range_alone(p, list, c, dt, q0, q1);
}
std::int64_t pair_range_avx512(const Particles &p, PairList &list, const PairwiseCoefficients &c,
                               double dt, std::size_t q0, std::size_t q1) {
  return range_alone(p, list, c, dt, q0, q1);
}

std::int64_t pair_forces_avx512(Particles &p, PairList &list, const UniformCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks) {
  return pass(p, list, c, dt, scratch, hooks);
}
std::int64_t pair_forces_avx512(Particles &p, PairList &list, const SpeciesCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks) {
  return pass(p, list, c, dt, scratch, hooks);
}
std::int64_t pair_forces_avx512(Particles &p, PairList &list, const PairwiseCoefficients &c,
                                double dt, ForceScratch &scratch, const BlockHooks &hooks) {
  return pass(p, list, c, dt, scratch, hooks);
}

} // namespace granlift::detail
