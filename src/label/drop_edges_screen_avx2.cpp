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

// The z of eight packed xyz triples from triple p on are floats 2, 5, ..., 23
// of the three 8-float loads at p, p + 8, p + 16; their positions modulo 8
// (2, 5 | 0, 3, 6 | 1, 4, 7) do not overlap, so two blends put all eight in
// one register, pixel kPixelOfLane[lane] in each lane: no shuffle. Every
// group (whatever triple it starts at) comes out in the same lane order, so
// the comparisons pair the right pixels and only the result bits need
// reordering (kPixelBits).
constexpr int kPixelOfLane[8] = {2, 5, 0, 3, 6, 1, 4, 7};

TRAVD_INLINE __m256 load_z8_lanes(const float* p) {
  const __m256 t = _mm256_blend_ps(_mm256_loadu_ps(p), _mm256_loadu_ps(p + 8), 0b0100'1001);
  return _mm256_blend_ps(t, _mm256_loadu_ps(p + 16), 0b1001'0010);
}

// kPixelBits.of[lane mask] = the same bits in pixel order.
struct PixelBits {
  std::uint8_t of[256];
};
constexpr PixelBits make_pixel_bits() {
  PixelBits bits{};
  for (unsigned mask = 0; mask < 256; ++mask) {
    unsigned out = 0;
    for (int lane = 0; lane < 8; ++lane) out |= ((mask >> lane) & 1u) << kPixelOfLane[lane];
    bits.of[mask] = static_cast<std::uint8_t>(out);
  }
  return bits;
}
constexpr PixelBits kPixelBits = make_pixel_bits();

TRAVD_INLINE std::uint64_t candidates8(__m256 z, __m256 zo, __m256 s) {
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 lo = _mm256_min_ps(z, zo);
  const __m256 d = _mm256_and_ps(_mm256_sub_ps(zo, z), abs_mask);
  const __m256 jump = _mm256_cmp_ps(d, _mm256_mul_ps(_mm256_mul_ps(s, lo), lo), _CMP_GT_OQ);
  const __m256 one_nan = _mm256_xor_ps(_mm256_cmp_ps(z, z, _CMP_UNORD_Q), _mm256_cmp_ps(zo, zo, _CMP_UNORD_Q));
  return kPixelBits.of[static_cast<unsigned>(_mm256_movemask_ps(_mm256_or_ps(jump, one_nan)))];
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
    const __m256 zk = load_z8_lanes(p + 3 * k);
    const std::uint64_t bits = candidates8(zk, load_z8_lanes(p + 3 * k + 3), s);
    if (below != 0) out.below[k / 64] |= candidates8(zk, load_z8_lanes(p + 3 * (k + below)), s) << (k % 64);
    out.right[k / 64] |= bits << (k % 64);
  }
  right_done = k;
  if (below == 0) {
    below_done = n;
    return;
  }
  for (; k + 8 <= n; k += 8) {
    out.below[k / 64] |= candidates8(load_z8_lanes(p + 3 * k), load_z8_lanes(p + 3 * (k + below)), s) << (k % 64);
  }
  below_done = k;
}

}  // namespace travd::drop_screen
