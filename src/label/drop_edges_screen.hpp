// Internal to find_drop_edges(): the screen that finds, a chunk of a row at a
// time, the few pixel pairs its per-pair test has anything to do for.
//
// Why: the test (drop_edges.cpp) looks at every horizontal and vertical pair
// of a 640x480 image, 600 k pairs, and acts on few of them: a depth jump
// either way, or (for shadows) exactly one side without a return. Its
// branches per pair cost more than the pass's memory; the screen is
// branch-free over the z values and the test then runs only on the flagged
// pairs, in the same order: the same output. Two screens: the scalar
// reference below (GCC vectorises it for baseline x86-64) and an AVX2 kernel
// (drop_edges_screen_avx2.cpp, eight pixels a step) that sets the same bits.
//
// Contract: a pair the test could act on is always flagged (a superset):
//   (a) exactly one of z, zo is NaN: flagged exactly;
//   (b) zo - z > jump z^2 or z - zo > jump zo^2 (the test's jumps): then
//       |zo - z| > kSlack jump min(z, zo)^2. With jump >= 0 every rounded
//       step of the right side is at most the test's own (multiplying by
//       kSlack <= 1 first, each float operation monotonic), so no rounding
//       can drop a pair the test would take. The caller runs every pair for
//       jump < 0 (or NaN).
// z points at the z of the chunk's first pixel, stride 3 floats (packed
// xyz); below = offset in pixels of the row below (0: no row below). Plain
// data only between the two translation units (see grid/cell_keys.hpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace travd::drop_screen {

inline constexpr std::size_t kChunk = 256;
inline constexpr float kSlack = 0.99f;

// Bit k % 64 of word k / 64: the pair (k, k + 1), resp. (k, k + below), of
// the chunk's pixel k is flagged.
struct PairBits {
  std::uint64_t right[kChunk / 64];
  std::uint64_t below[kChunk / 64];
};

inline bool candidate(float z, float zo, float scaled_jump) {
  const float lo = z < zo ? z : zo;
  const bool jump = std::fabs(zo - z) > scaled_jump * lo * lo;  // false when either is NaN
  return jump | ((z != z) != (zo != zo));
}

// The scalar reference: pairs (k, k + 1) for k in [right_from, n_right),
// (k, k + below) for k in [below_from, n) when below > 0, into bits that
// are zero (or set by the AVX2 kernel below those bounds).
inline void flag_pairs_scalar(const float* z, std::size_t n, std::size_t n_right, std::size_t below, float jump,
                              PairBits& out, std::size_t right_from = 0, std::size_t below_from = 0) {
  const float s = kSlack * jump;
  for (std::size_t k = right_from; k < n_right; ++k) {
    out.right[k / 64] |= std::uint64_t{candidate(z[3 * k], z[3 * k + 3], s)} << (k % 64);
  }
  if (below == 0) return;
  const float* zb = z + 3 * below;
  for (std::size_t k = below_from; k < n; ++k) {
    out.below[k / 64] |= std::uint64_t{candidate(z[3 * k], zb[3 * k], s)} << (k % 64);
  }
}

// Defined in drop_edges_screen_avx2.cpp; call only when the CPU has AVX2.
// Zeroes out, sets the bits of whole groups of eight pixels and returns in
// right_done / below_done where the scalar reference must take over.
void flag_pairs_avx2(const float* z, std::size_t n, std::size_t n_right, std::size_t below, float jump,
                     PairBits& out, std::size_t& right_done, std::size_t& below_done);

}  // namespace travd::drop_screen
