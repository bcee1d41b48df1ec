// Internal to cell_keys_avx2.cpp, for its AVX-512 build only
// (cell_keys_avx512vl.cpp): the cell keys of sixteen points per step in
// 512-bit vectors, lane by lane the float operations of the reference
// (cell_keys.hpp) in its order, plain _mm512_mul_ps / _mm512_add_ps, never a
// fused multiply-add. Why: on a CPU with 512-bit data paths a step costs
// about what the AVX2 kernel's eight-point step does, and the lane masks are
// mask registers, so no movemask. Same keys and flags bit for bit
// (tests/grid holds every kernel against the scalar reference).
//
// Contract: include only where __AVX512F__ is defined; plain data and
// intrinsics, everything in an anonymous namespace (cell_keys.hpp says why).
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "core/inline_hints.hpp"
#include "grid/cell_keys.hpp"

namespace travd::grid_detail {
namespace {

struct Lanes16 {
  __m512 x, y, z;
};

// Sixteen packed xyz triples (48 floats) into x, y and z, lane i = triple i:
// two two-source permutes per coordinate. Coordinate k of triple j is float
// 3 j + k: the first permute takes those below 32 from (a, b), the second
// keeps them (lanes 0-10, or 0-9 for z) and adds the rest from c (index
// 16 + 3 j + k - 32).
TRAVD_INLINE Lanes16 load_xyz16(const float* p) {
  const __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), c = _mm512_loadu_ps(p + 32);
  const __m512 x = _mm512_permutex2var_ps(a, _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0), b);
  const __m512 y = _mm512_permutex2var_ps(a, _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0), b);
  const __m512 z = _mm512_permutex2var_ps(a, _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0), b);
  return {_mm512_permutex2var_ps(x, _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29), c),
          _mm512_permutex2var_ps(y, _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30), c),
          _mm512_permutex2var_ps(z, _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31), c)};
}

TRAVD_INLINE __m512 abs16(__m512 v) {
  return _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(v), _mm512_set1_epi32(0x7fffffff)));
}

// |v| < limit lane by lane (ordered: NaN fails).
TRAVD_INLINE __mmask16 below16(__m512 v, __m512 limit) { return _mm512_cmp_ps_mask(abs16(v), limit, _CMP_LT_OQ); }

struct Constants16 {
  __m512 r[3][3], t[3], inv_cell, max_index, infinity, skip_scale, skip_min_rows;
};

TRAVD_INLINE Constants16 constants16(const KeyTransform& kt) {
  Constants16 c;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) c.r[a][b] = _mm512_set1_ps(kt.rotation[a][b]);
    c.t[a] = _mm512_set1_ps(kt.translation[a]);
  }
  c.inv_cell = _mm512_set1_ps(kt.inv_cell);
  c.max_index = _mm512_set1_ps(kMaxIndexF);
  c.infinity = _mm512_castsi512_ps(_mm512_set1_epi32(0x7f800000));
  c.skip_scale = _mm512_set1_ps(kt.skip_scale);
  c.skip_min_rows = _mm512_set1_ps(kt.skip_min_rows);
  return c;
}

// Row a of R q + t, associated as cell_keys.hpp says.
TRAVD_INLINE __m512 transform_row16(const Constants16& c, int a, const Lanes16& p) {
  const __m512 yz = _mm512_add_ps(_mm512_mul_ps(c.r[a][1], p.y), _mm512_mul_ps(c.r[a][2], p.z));
  return _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(c.r[a][0], p.x), yz), c.t[a]);
}

// floor(s) + kIndexBias; exact in the lanes that pass the range test.
TRAVD_INLINE __m512i biased_index16(__m512 s) {
  const __m512 f = _mm512_roundscale_ps(s, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  return _mm512_add_epi32(_mm512_cvttps_epi32(f), _mm512_set1_epi32(kIndexBias));
}

// Keys of sixteen points; returns the has-cell bits (lane i = bit i) and sets
// *normal_bits to the normal-finite bits. skip_bits: the lanes the footprint
// skip may drop (0 when it is off: the test is then not computed at all).
TRAVD_INLINE unsigned keys16(bool transform, const Constants16& c, const float* points, const float* normals,
                             unsigned skip_bits, std::uint64_t* keys, unsigned* normal_bits) {
  const Lanes16 p = load_xyz16(points);
  const Lanes16 n = load_xyz16(normals);
  const __mmask16 finite = below16(n.x, c.infinity) & below16(n.y, c.infinity) & below16(n.z, c.infinity);
  *normal_bits = finite;
  const Lanes16 q =
      transform ? Lanes16{transform_row16(c, 0, p), transform_row16(c, 1, p), transform_row16(c, 2, p)} : p;
  const __m512 sx = _mm512_mul_ps(q.x, c.inv_cell), sy = _mm512_mul_ps(q.y, c.inv_cell),
               sz = _mm512_mul_ps(q.z, c.inv_cell);
  __mmask16 valid = below16(sx, c.max_index) & below16(sy, c.max_index) & below16(sz, c.max_index);
  if (skip_bits != 0) {
    const __m512 along =
        _mm512_add_ps(_mm512_mul_ps(n.x, p.x), _mm512_add_ps(_mm512_mul_ps(n.y, p.y), _mm512_mul_ps(n.z, p.z)));
    const __m512 range2 =
        _mm512_add_ps(_mm512_mul_ps(p.x, p.x), _mm512_add_ps(_mm512_mul_ps(p.y, p.y), _mm512_mul_ps(p.z, p.z)));
    const __mmask16 spans = _mm512_cmp_ps_mask(_mm512_mul_ps(abs16(along), c.skip_scale),
                                               _mm512_mul_ps(range2, c.skip_min_rows), _CMP_GE_OQ);
    valid &= static_cast<__mmask16>(~(spans & finite & skip_bits));
  }
  const __m512i ux = biased_index16(sx), uy = biased_index16(sy), uz = biased_index16(sz);
  // 64-bit key = ux << 42 | uy << 21 | uz as 32-bit halves (u < 2^21), zero without a cell.
  const __m512i lo = _mm512_maskz_or_epi32(valid, _mm512_slli_epi32(uy, kIndexBits), uz);
  const __m512i hi =
      _mm512_maskz_or_epi32(valid, _mm512_slli_epi32(ux, 2 * kIndexBits - 32), _mm512_srli_epi32(uy, 32 - kIndexBits));
  // Interleaving within 128-bit quarters gives keys (0 1 4 5 8 9 12 13) and
  // (2 3 6 7 10 11 14 15); a permute of their 64-bit elements orders them.
  const __m512i a = _mm512_unpacklo_epi32(lo, hi), b = _mm512_unpackhi_epi32(lo, hi);
  _mm512_storeu_si512(keys, _mm512_permutex2var_epi64(a, _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11), b));
  _mm512_storeu_si512(keys + 8, _mm512_permutex2var_epi64(a, _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15), b));
  return valid;
}

}  // namespace
}  // namespace travd::grid_detail
