// AVX2 kernel of the cell keys (cell_keys.hpp has the formula): eight points
// per step, the reference's float operations lane by lane in the same order
// (plain _mm256_mul_ps / _mm256_add_ps, never a fused multiply-add).
//
// Built alone with -mavx2 -mfma (src/grid/CMakeLists.txt); called only when
// cpu_has_avx2_fma() (core/cpu_features.hpp) says the CPU has both.
// cell_keys_avx512vl.cpp builds this file again under another name, with
// sixteen-point steps in 512-bit vectors first (cell_keys_zmm.hpp).
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "core/inline_hints.hpp"
#include "grid/cell_keys.hpp"
#if defined(__AVX512F__)
#include "grid/cell_keys_zmm.hpp"
#endif

namespace travd::grid_detail {
namespace {

struct Lanes {
  __m256 x, y, z;
};

// Eight packed xyz triples (24 floats) into three registers, lane i = triple i:
// each 128-bit half of the three loads holds four triples, which four shuffles
// per half sort into x, y and z.
Lanes load_xyz8(const float* p) {
  __m256 m03 = _mm256_castps128_ps256(_mm_loadu_ps(p));
  __m256 m14 = _mm256_castps128_ps256(_mm_loadu_ps(p + 4));
  __m256 m25 = _mm256_castps128_ps256(_mm_loadu_ps(p + 8));
  m03 = _mm256_insertf128_ps(m03, _mm_loadu_ps(p + 12), 1);
  m14 = _mm256_insertf128_ps(m14, _mm_loadu_ps(p + 16), 1);
  m25 = _mm256_insertf128_ps(m25, _mm_loadu_ps(p + 20), 1);
  const __m256 xy = _mm256_shuffle_ps(m14, m25, _MM_SHUFFLE(2, 1, 3, 2));
  const __m256 yz = _mm256_shuffle_ps(m03, m14, _MM_SHUFFLE(1, 0, 2, 1));
  return {_mm256_shuffle_ps(m03, xy, _MM_SHUFFLE(2, 0, 3, 0)), _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0)),
          _mm256_shuffle_ps(yz, m25, _MM_SHUFFLE(3, 0, 3, 1))};
}

__m256 abs_ps(__m256 v) { return _mm256_and_ps(v, _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff))); }

// |v| < limit lane by lane (ordered: NaN fails).
__m256 below(__m256 v, __m256 limit) { return _mm256_cmp_ps(abs_ps(v), limit, _CMP_LT_OQ); }

struct Constants {
  __m256 r[3][3], t[3], inv_cell, max_index, infinity, skip_scale, skip_min_rows;
};

// Row a of R q + t, associated as cell_keys.hpp says.
TRAVD_INLINE __m256 transform_row(const Constants& c, int a, const Lanes& p) {
  const __m256 yz = _mm256_add_ps(_mm256_mul_ps(c.r[a][1], p.y), _mm256_mul_ps(c.r[a][2], p.z));
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(c.r[a][0], p.x), yz), c.t[a]);
}

// floor(s) + kIndexBias; exact in the lanes that pass the range test (|s| < 2^20).
TRAVD_INLINE __m256i biased_index(__m256 s) {
  return _mm256_add_epi32(_mm256_cvttps_epi32(_mm256_floor_ps(s)), _mm256_set1_epi32(kIndexBias));
}

// The lanes whose footprint test (cell_keys.hpp) says drop, among those
// whose bit is set in skip_bits (lane i = bit i) and whose normal is finite.
TRAVD_INLINE __m256 dropped(const Constants& c, const Lanes& p, const Lanes& n, __m256 finite, unsigned skip_bits) {
  const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  const __m256i chosen =
      _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(skip_bits)), lane_bit), lane_bit);
  const __m256 along =
      _mm256_add_ps(_mm256_mul_ps(n.x, p.x), _mm256_add_ps(_mm256_mul_ps(n.y, p.y), _mm256_mul_ps(n.z, p.z)));
  const __m256 range2 =
      _mm256_add_ps(_mm256_mul_ps(p.x, p.x), _mm256_add_ps(_mm256_mul_ps(p.y, p.y), _mm256_mul_ps(p.z, p.z)));
  const __m256 spans = _mm256_cmp_ps(_mm256_mul_ps(abs_ps(along), c.skip_scale),
                                     _mm256_mul_ps(range2, c.skip_min_rows), _CMP_GE_OQ);
  return _mm256_and_ps(_mm256_and_ps(spans, finite), _mm256_castsi256_ps(chosen));
}

// Keys of eight points; returns the has-cell bits (lane i = bit i) and sets
// *normal_bits to the normal-finite bits. skip_bits: the lanes the footprint
// skip may drop (0 when it is off: the test is then not computed at all).
TRAVD_INLINE unsigned keys8(bool transform, const Constants& c, const float* points, const float* normals,
                            unsigned skip_bits, std::uint64_t* keys, unsigned* normal_bits) {
  const Lanes p = load_xyz8(points);
  const Lanes n = load_xyz8(normals);
  const __m256 finite =
      _mm256_and_ps(_mm256_and_ps(below(n.x, c.infinity), below(n.y, c.infinity)), below(n.z, c.infinity));
  *normal_bits = static_cast<unsigned>(_mm256_movemask_ps(finite));
  const Lanes q = transform ? Lanes{transform_row(c, 0, p), transform_row(c, 1, p), transform_row(c, 2, p)} : p;
  const __m256 sx = _mm256_mul_ps(q.x, c.inv_cell), sy = _mm256_mul_ps(q.y, c.inv_cell),
               sz = _mm256_mul_ps(q.z, c.inv_cell);
  __m256 valid =
      _mm256_and_ps(_mm256_and_ps(below(sx, c.max_index), below(sy, c.max_index)), below(sz, c.max_index));
  if (skip_bits != 0) valid = _mm256_andnot_ps(dropped(c, p, n, finite, skip_bits), valid);
  const __m256i ux = biased_index(sx), uy = biased_index(sy), uz = biased_index(sz);
  // 64-bit key = ux << 42 | uy << 21 | uz as 32-bit halves (u < 2^21).
  const __m256i keep = _mm256_castps_si256(valid);
  const __m256i lo = _mm256_and_si256(_mm256_or_si256(_mm256_slli_epi32(uy, kIndexBits), uz), keep);
  const __m256i hi = _mm256_and_si256(
      _mm256_or_si256(_mm256_slli_epi32(ux, 2 * kIndexBits - 32), _mm256_srli_epi32(uy, 32 - kIndexBits)), keep);
  // Interleaving within 128-bit halves gives keys (0 1 4 5) and (2 3 6 7).
  const __m256i k0145 = _mm256_unpacklo_epi32(lo, hi), k2367 = _mm256_unpackhi_epi32(lo, hi);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(keys), _mm256_permute2x128_si256(k0145, k2367, 0x20));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(keys + 4), _mm256_permute2x128_si256(k0145, k2367, 0x31));
  return static_cast<unsigned>(_mm256_movemask_ps(valid));
}

}  // namespace

#ifndef TRAVD_CELL_KEYS_ENTRY
#define TRAVD_CELL_KEYS_ENTRY cell_keys_avx2
#endif

void TRAVD_CELL_KEYS_ENTRY(const KeyTransform& kt, const float* points, const float* normals, std::size_t count,
                    const std::uint64_t* skippable, const KeyBlock& out) {
  Constants c;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) c.r[a][b] = _mm256_set1_ps(kt.rotation[a][b]);
    c.t[a] = _mm256_set1_ps(kt.translation[a]);
  }
  c.inv_cell = _mm256_set1_ps(kt.inv_cell);
  c.max_index = _mm256_set1_ps(kMaxIndexF);
  c.infinity = _mm256_castsi256_ps(_mm256_set1_epi32(0x7f800000));
  c.skip_scale = _mm256_set1_ps(kt.skip_scale);
  c.skip_min_rows = _mm256_set1_ps(kt.skip_min_rows);
  const bool skip = skippable != nullptr && kt.skip_min_rows > 0.0f;
  // The 8 skippable bits of points i..i+7 (i a multiple of 8: one word).
  const auto skip_bits = [skip, skippable](std::size_t i) {
    return skip ? static_cast<unsigned>((skippable[i / 64] >> (i % 64)) & 0xffu) : 0u;
  };
  for (std::size_t w = 0; w < (count + 63) / 64; ++w) out.has_cell[w] = out.normal_ok[w] = 0;
  const auto put = [&out](std::size_t i, unsigned cell_bits, unsigned normal_bits) {
    out.has_cell[i / 64] |= std::uint64_t{cell_bits} << (i % 64);
    out.normal_ok[i / 64] |= std::uint64_t{normal_bits} << (i % 64);
  };
  std::size_t i = 0;
  unsigned normal_bits = 0;
#if defined(__AVX512F__)
  // The AVX-512 build: sixteen points per step (cell_keys_zmm.hpp), the
  // last 0-15 by the eight-point steps below.
  const Constants16 c16 = constants16(kt);
  const auto skip_bits16 = [skip, skippable](std::size_t j) {
    return skip ? static_cast<unsigned>((skippable[j / 64] >> (j % 64)) & 0xffffu) : 0u;
  };
  if (kt.transform) {
    for (; i + 16 <= count; i += 16) {
      const unsigned cell_bits =
          keys16(true, c16, points + 3 * i, normals + 3 * i, skip_bits16(i), out.keys + i, &normal_bits);
      put(i, cell_bits, normal_bits);
    }
  } else {
    for (; i + 16 <= count; i += 16) {
      const unsigned cell_bits =
          keys16(false, c16, points + 3 * i, normals + 3 * i, skip_bits16(i), out.keys + i, &normal_bits);
      put(i, cell_bits, normal_bits);
    }
  }
#endif
  // The transform test hoisted out of the loop (keys8 is inlined in both).
  if (kt.transform) {
    for (; i + 8 <= count; i += 8) {
      const unsigned cell_bits =
          keys8(true, c, points + 3 * i, normals + 3 * i, skip_bits(i), out.keys + i, &normal_bits);
      put(i, cell_bits, normal_bits);
    }
  } else {
    for (; i + 8 <= count; i += 8) {
      const unsigned cell_bits =
          keys8(false, c, points + 3 * i, normals + 3 * i, skip_bits(i), out.keys + i, &normal_bits);
      put(i, cell_bits, normal_bits);
    }
  }
  if (i == count) return;
  // The last 1-7 points through copies padded with NaN (no cell, no normal),
  // so no load reads past the caller's arrays.
  float p[24], n[24];
  std::uint64_t k[8];
  const std::size_t rest = count - i;
  for (std::size_t j = 0; j < 24; ++j) {
    p[j] = j < 3 * rest ? points[3 * i + j] : __builtin_nanf("");
    n[j] = j < 3 * rest ? normals[3 * i + j] : __builtin_nanf("");
  }
  const unsigned tail_skip = skip_bits(i) & ((1u << rest) - 1u);
  const unsigned cell_bits = keys8(kt.transform, c, p, n, tail_skip, k, &normal_bits);
  put(i, cell_bits, normal_bits);
  for (std::size_t j = 0; j < rest; ++j) out.keys[i + j] = k[j];
}

}  // namespace travd::grid_detail
