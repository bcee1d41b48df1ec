// Internal to the normals stage's AVX2 kernel (normals_avx2.cpp, also built
// as normals_avx512vl.cpp): its vector helpers, the 4x4 transposes, the packed
// xyz store and load, the exact int64 conversions and the window sum (the
// eigen step is in normals_avx2_eigen.hpp).
//
// Contract: include only from a translation unit built with -mavx2 -mfma (or
// more), inside nothing; everything here has internal linkage and is meant to
// be inlined, and nothing from Eigen or std is used (normals_kernel.hpp says
// why).
#pragma once

#include <immintrin.h>

#include <cstddef>

#include "core/inline_hints.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

using Index = std::ptrdiff_t;

// GCC does not inline every helper on its own at -O2 (core/inline_hints.hpp);
// these are all meant to dissolve.

TRAVD_INLINE int min_int(int a, int b) { return a < b ? a : b; }
TRAVD_INLINE int max_int(int a, int b) { return a > b ? a : b; }

// Start of integral row `integral_row` in the ring (KernelView::ring), whose
// entries have this kernel's layout (kSimdEntryWords).
TRAVD_INLINE double* ring_slot(const KernelView& k, int integral_row) {
  return k.ring + static_cast<Index>(integral_row % k.ring_rows) * k.ring_row_entries * kSimdEntryWords;
}

// All ones in the lanes whose depth is in [min_depth_f, max_depth_f] (NaN fails).
TRAVD_INLINE __m256 has_depth8(const KernelView& k, __m256 z) {
  return _mm256_and_ps(_mm256_cmp_ps(z, _mm256_set1_ps(k.min_depth_f), _CMP_GE_OQ),
                       _mm256_cmp_ps(z, _mm256_set1_ps(k.max_depth_f), _CMP_LE_OQ));
}

// The bits of kRoundingShift (normals_kernel.hpp): adding it to a double of
// magnitude below 2^51 rounds that to an integer held in the low mantissa
// bits, so the sum's bits minus these are the integer as int64; the reverse
// turns an int64 below 2^51 into its double exactly.
inline constexpr long long kRoundingShiftBits = 0x4338000000000000LL;
static_assert(__builtin_bit_cast(long long, kRoundingShift) == kRoundingShiftBits);

// An exact int64 -> double for |v| < 2^51 (one instruction with AVX-512DQ).
TRAVD_INLINE __m256d int64_to_double(__m256i v) {
#if defined(__AVX512DQ__) && defined(__AVX512VL__)
  return _mm256_cvtepi64_pd(v);
#else
  return _mm256_sub_pd(_mm256_castsi256_pd(_mm256_add_epi64(v, _mm256_set1_epi64x(kRoundingShiftBits))),
                       _mm256_set1_pd(kRoundingShift));
#endif
}

// Rows r0..r3 become columns: afterwards r_i holds lane i of each input.
TRAVD_INLINE void transpose4(__m256d& r0, __m256d& r1, __m256d& r2, __m256d& r3) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1);
  const __m256d t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3);
  const __m256d t3 = _mm256_unpackhi_pd(r2, r3);
  r0 = _mm256_permute2f128_pd(t0, t2, 0x20);
  r1 = _mm256_permute2f128_pd(t1, t3, 0x20);
  r2 = _mm256_permute2f128_pd(t0, t2, 0x31);
  r3 = _mm256_permute2f128_pd(t1, t3, 0x31);
}

// The int64 form of transpose4 (the same moves of 64-bit lanes).
TRAVD_INLINE void transpose4(__m256i& r0, __m256i& r1, __m256i& r2, __m256i& r3) {
  __m256d d0 = _mm256_castsi256_pd(r0);
  __m256d d1 = _mm256_castsi256_pd(r1);
  __m256d d2 = _mm256_castsi256_pd(r2);
  __m256d d3 = _mm256_castsi256_pd(r3);
  transpose4(d0, d1, d2, d3);
  r0 = _mm256_castpd_si256(d0);
  r1 = _mm256_castpd_si256(d1);
  r2 = _mm256_castpd_si256(d2);
  r3 = _mm256_castpd_si256(d3);
}

// Eight (x, y, z) triples to 24 packed floats, and back (load_xyz8). Pure
// data movement, so the AVX-512VL build's two-source permutes (6 operations
// instead of 15) store the very same bits.
#if defined(__AVX512VL__)
TRAVD_INLINE void store_xyz8(float* dst, __m256 x, __m256 y, __m256 z) {
  // Lanes taken from y are numbered 8..15; the third operand's lanes are filled in under the mask.
  const __m256 o0 = _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(x, _mm256_setr_epi32(0, 8, 0, 1, 9, 0, 2, 10), y),
                                               0x24, _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 0, 0), z);
  const __m256 o1 =
      _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(x, _mm256_setr_epi32(0, 3, 11, 0, 4, 12, 0, 5), y), 0x49,
                                 _mm256_setr_epi32(2, 0, 0, 3, 0, 0, 4, 0), z);
  const __m256 o2 =
      _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(x, _mm256_setr_epi32(13, 0, 6, 14, 0, 7, 15, 0), y), 0x92,
                                 _mm256_setr_epi32(0, 5, 0, 0, 6, 0, 0, 7), z);
  _mm256_storeu_ps(dst, o0);
  _mm256_storeu_ps(dst + 8, o1);
  _mm256_storeu_ps(dst + 16, o2);
}

TRAVD_INLINE void load_xyz8(const float* src, __m256& x, __m256& y, __m256& z) {
  const __m256 o0 = _mm256_loadu_ps(src);
  const __m256 o1 = _mm256_loadu_ps(src + 8);
  const __m256 o2 = _mm256_loadu_ps(src + 16);
  x = _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(o0, _mm256_setr_epi32(0, 3, 6, 9, 12, 15, 0, 0), o1), 0xc0,
                                 _mm256_setr_epi32(0, 0, 0, 0, 0, 0, 2, 5), o2);
  y = _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(o0, _mm256_setr_epi32(1, 4, 7, 10, 13, 0, 0, 0), o1), 0xe0,
                                 _mm256_setr_epi32(0, 0, 0, 0, 0, 0, 3, 6), o2);
  z = _mm256_mask_permutexvar_ps(_mm256_permutex2var_ps(o0, _mm256_setr_epi32(2, 5, 8, 11, 14, 0, 0, 0), o1), 0xe0,
                                 _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 4, 7), o2);
}
#else
TRAVD_INLINE void store_xyz8(float* dst, __m256 x, __m256 y, __m256 z) {
  const __m256i i0 = _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2);
  const __m256i i1 = _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5);
  const __m256i i2 = _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7);
  const __m256 o0 =
      _mm256_blend_ps(_mm256_blend_ps(_mm256_permutevar8x32_ps(x, i0), _mm256_permutevar8x32_ps(y, i0), 0x92),
                      _mm256_permutevar8x32_ps(z, i0), 0x24);
  const __m256 o1 =
      _mm256_blend_ps(_mm256_blend_ps(_mm256_permutevar8x32_ps(x, i1), _mm256_permutevar8x32_ps(y, i1), 0x24),
                      _mm256_permutevar8x32_ps(z, i1), 0x49);
  const __m256 o2 =
      _mm256_blend_ps(_mm256_blend_ps(_mm256_permutevar8x32_ps(x, i2), _mm256_permutevar8x32_ps(y, i2), 0x49),
                      _mm256_permutevar8x32_ps(z, i2), 0x92);
  _mm256_storeu_ps(dst, o0);
  _mm256_storeu_ps(dst + 8, o1);
  _mm256_storeu_ps(dst + 16, o2);
}

TRAVD_INLINE void load_xyz8(const float* src, __m256& x, __m256& y, __m256& z) {
  const __m256 o0 = _mm256_loadu_ps(src);
  const __m256 o1 = _mm256_loadu_ps(src + 8);
  const __m256 o2 = _mm256_loadu_ps(src + 16);
  x = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(o0, o1, 0x92), o2, 0x24),
                               _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
  y = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(o0, o1, 0x24), o2, 0x49),
                               _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6));
  z = _mm256_permutevar8x32_ps(_mm256_blend_ps(_mm256_blend_ps(o0, o1, 0x49), o2, 0x92),
                               _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
}
#endif

// Sums of one integral entry (kSimdEntryWords layout: two vectors of four
// int64) over the window whose corner entries are at t0 / t1 (top row, left /
// right column) and b0 / b1 (bottom row): (B[c1] - B[c0]) - (T[c1] - T[c0]),
// modulo 2^64, exact because every window sum is far below 2^63
// (normals_kernel.hpp).
TRAVD_INLINE void window_sum(const double* t0, const double* t1, const double* b0, const double* b1, __m256i& s0,
                             __m256i& s1) {
  const auto at = [](const double* e, int half)
                      TRAVD_LAMBDA_INLINE { return _mm256_load_si256(reinterpret_cast<const __m256i*>(e) + half); };
  s0 = _mm256_sub_epi64(_mm256_sub_epi64(at(b1, 0), at(b0, 0)), _mm256_sub_epi64(at(t1, 0), at(t0, 0)));
  s1 = _mm256_sub_epi64(_mm256_sub_epi64(at(b1, 1), at(b0, 1)), _mm256_sub_epi64(at(t1, 1), at(t0, 1)));
}

}  // namespace
}  // namespace travd::normals_detail
