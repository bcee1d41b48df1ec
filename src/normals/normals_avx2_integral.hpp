// Internal to the normals stage's AVX2 kernel (normals_avx2.cpp, also built
// as normals_avx512vl.cpp): one integral row of the band from a padded depth
// row and its edge flags, 4 pixels at a time: the quantised point channels
// formed side by side as int64, transposed into one entry per pixel (the
// 64-byte layout of kSimdEntryWords, normals_kernel.hpp) and added into the
// running row prefix as 2 vectors.
//
// Contract: as normals_avx2_simd.hpp (include only from that kernel's
// translation unit; internal linkage, nothing from Eigen or std). The
// quantisation is the scalar kernel's, operation for operation.
#pragma once

#include <immintrin.h>

#include "core/inline_hints.hpp"
#include "normals/normals_avx2_simd.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

// An entry as two vectors of four int64 (normals_kernel.hpp, kSimdEntryWords).
inline __m256i* entries(double* slot) { return reinterpret_cast<__m256i*>(slot); }
inline const __m256i* entries(const double* slot) { return reinterpret_cast<const __m256i*>(slot); }

// round_half_even(v) as int64 where valid, else 0: the scalar kernel's
// (v + 1.5 * 2^52) - 1.5 * 2^52, whose bits before the subtraction are those
// of 1.5 * 2^52 plus the rounded integer (|v| < 2^51).
TRAVD_INLINE __m256i quantised(__m256d v, __m256i valid) {
  const __m256i rounded = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(v, _mm256_set1_pd(kRoundingShift))),
                                           _mm256_set1_epi64x(kRoundingShiftBits));
  return _mm256_and_si256(rounded, valid);
}

// One pixel's entry into the running row prefix, plus the integral row above.
TRAVD_INLINE void accumulate(const __m256i* above, __m256i* at, __m256i e0, __m256i e1, __m256i& acc0, __m256i& acc1) {
  acc0 = _mm256_add_epi64(acc0, e0);
  acc1 = _mm256_add_epi64(acc1, e1);
  _mm256_store_si256(at, _mm256_add_epi64(_mm256_load_si256(above), acc0));
  _mm256_store_si256(at + 1, _mm256_add_epi64(_mm256_load_si256(above + 1), acc1));
}

// Image row r -> integral row r + 1. Lanes past the last column read NaN
// pads, contribute nothing and land in the slot's spare entries.
TRAVD_INLINE void build_integral_row(const KernelView& k, int r, const float* depth_row) {
  const __m256i* prev = entries(ring_slot(k, r));
  __m256i* out = entries(ring_slot(k, r + 1));
  const __m128 min_depth = _mm_set1_ps(k.min_depth_f);
  const __m128 max_depth = _mm_set1_ps(k.max_depth_f);
  const __m256d row_yq = _mm256_set1_pd(k.row_yq[r]);
  const __m256d inv_quantum = _mm256_set1_pd(8192.0);
  __m256i acc0 = _mm256_setzero_si256();
  __m256i acc1 = _mm256_setzero_si256();
  for (int u = 0; u < k.width_px; u += 4) {
    const __m128 zf = _mm_loadu_ps(depth_row + u);
    const __m128 valid_f = _mm_and_ps(_mm_cmp_ps(zf, min_depth, _CMP_GE_OQ), _mm_cmp_ps(zf, max_depth, _CMP_LE_OQ));
    const __m256i valid = _mm256_cvtepi32_epi64(_mm_castps_si128(valid_f));
    const __m256d zd = _mm256_cvtps_pd(zf);
    const __m256i x = quantised(_mm256_mul_pd(_mm256_loadu_pd(k.col_xq + u), zd), valid);
    const __m256i y = quantised(_mm256_mul_pd(row_yq, zd), valid);
    const __m256i z = quantised(_mm256_mul_pd(zd, inv_quantum), valid);
    // |x|, |y|, |z| < 2^31: the signed 32 x 32 -> 64-bit products are exact.
    __m256i xx = _mm256_mul_epi32(x, x);
    __m256i xy = _mm256_mul_epi32(x, y);
    __m256i xz = _mm256_mul_epi32(x, z);
    __m256i yy = _mm256_mul_epi32(y, y);
    __m256i yz = _mm256_mul_epi32(y, z);
    __m256i zz = _mm256_mul_epi32(z, z);
    const __m256i edges = _mm256_cvtepi32_epi64(_mm_cvttps_epi32(_mm_loadu_ps(k.edge_row + u)));
    const __m256i c =
        _mm256_add_epi64(_mm256_and_si256(valid, _mm256_set1_epi64x(1)), _mm256_slli_epi64(edges, kSimdEdgeShift));
    __m256i packed_xy = _mm256_add_epi64(x, _mm256_slli_epi64(y, 32));
    __m256i packed_zc = _mm256_add_epi64(z, _mm256_slli_epi64(c, 32));
    transpose4(xx, xy, xz, yy);
    transpose4(yz, zz, packed_xy, packed_zc);
    __m256i* at = out + 2 * static_cast<Index>(u + 1);
    const __m256i* above = prev + 2 * static_cast<Index>(u + 1);
    accumulate(above, at, xx, yz, acc0, acc1);
    accumulate(above + 2, at + 2, xy, zz, acc0, acc1);
    accumulate(above + 4, at + 4, xz, packed_xy, acc0, acc1);
    accumulate(above + 6, at + 6, yy, packed_zc, acc0, acc1);
  }
  // The right pad repeats entry w, so the windows may read columns past w.
  const int last_entry = k.width_px;
  const __m256i* last = out + 2 * static_cast<Index>(last_entry);
  const __m256i e0 = _mm256_load_si256(last);
  const __m256i e1 = _mm256_load_si256(last + 1);
  for (int j = 1; j <= kRingPadEntries; ++j) {
    __m256i* pad = out + 2 * static_cast<Index>(last_entry + j);
    _mm256_store_si256(pad, e0);
    _mm256_store_si256(pad + 1, e1);
  }
}

}  // namespace
}  // namespace travd::normals_detail
