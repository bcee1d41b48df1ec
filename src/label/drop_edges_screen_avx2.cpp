// AVX2 kernel of the drop-edge screen (drop_edges_screen.hpp has the test and
// its contract): eight pixels per step, the reference's float operations lane
// by lane (|zo - z| > (s * lo) * lo, lo = z < zo ? z : zo, which is what
// _mm256_min_ps computes, NaN included), so the bits are the reference's.
//
// Built alone with -mavx2 -mfma (src/label/CMakeLists.txt); called only when
// cpu_has_avx2_fma() says the CPU has them.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "core/inline_hints.hpp"
#include "label/drop_edges_screen.hpp"

namespace travd::drop_screen {
namespace {

// z of eight packed xyz triples starting at triple p (z = p[2], p[5], ...):
// each 128-bit half of three loads holds four triples.
TRAVD_INLINE __m256 load_z8(const float* p) {
  const __m256 m03 = _mm256_loadu2_m128(p + 12, p);
  const __m256 m14 = _mm256_loadu2_m128(p + 16, p + 4);
  const __m256 m25 = _mm256_loadu2_m128(p + 20, p + 8);
  const __m256 z01 = _mm256_shuffle_ps(m03, m14, _MM_SHUFFLE(1, 1, 2, 2));  // p2 p2 p5 p5
  const __m256 z23 = _mm256_shuffle_ps(m25, m25, _MM_SHUFFLE(3, 3, 0, 0));  // p8 p8 p11 p11
  return _mm256_shuffle_ps(z01, z23, _MM_SHUFFLE(2, 0, 2, 0));
}

TRAVD_INLINE unsigned candidates8(__m256 z, __m256 zo, __m256 s) {
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 lo = _mm256_min_ps(z, zo);
  const __m256 d = _mm256_and_ps(_mm256_sub_ps(zo, z), abs_mask);
  const __m256 jump = _mm256_cmp_ps(d, _mm256_mul_ps(_mm256_mul_ps(s, lo), lo), _CMP_GT_OQ);
  const __m256 one_nan = _mm256_xor_ps(_mm256_cmp_ps(z, z, _CMP_UNORD_Q), _mm256_cmp_ps(zo, zo, _CMP_UNORD_Q));
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_or_ps(jump, one_nan)));
}

}  // namespace

void flag_pairs_avx2(const float* z, std::size_t n, std::size_t n_right, std::size_t below, float jump,
                     PairBits& out, std::size_t& right_done, std::size_t& below_done) {
  for (std::size_t w = 0; w < kChunk / 64; ++w) out.right[w] = out.below[w] = 0;
  const __m256 s = _mm256_set1_ps(kSlack * jump);
  const float* p = z - 2;  // the chunk's first triple
  // Groups whose pixels k + 1 .. k + 8 all exist (k + 8 <= n_right), resp.
  // whose pixels below k .. k + 7 do.
  std::size_t k = 0;
  for (; k + 8 <= n_right; k += 8) {
    const __m256 zk = load_z8(p + 3 * k);
    std::uint64_t bits = candidates8(zk, load_z8(p + 3 * k + 3), s);
    if (below != 0) out.below[k / 64] |= std::uint64_t{candidates8(zk, load_z8(p + 3 * (k + below)), s)} << (k % 64);
    out.right[k / 64] |= bits << (k % 64);
  }
  right_done = k;
  if (below == 0) {
    below_done = n;
    return;
  }
  for (; k + 8 <= n; k += 8) {
    out.below[k / 64] |= std::uint64_t{candidates8(load_z8(p + 3 * k), load_z8(p + 3 * (k + below)), s)} << (k % 64);
  }
  below_done = k;
}

}  // namespace travd::drop_screen
