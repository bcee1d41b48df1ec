// Internal to find_drop_edges(): the screen that finds, a chunk of a row at a
// time, the few pixel pairs its per-pair test has anything to do for.
//
// Why: the test (drop_edges.cpp) looks at every horizontal and vertical pair
// of a 640x480 image, 600 k pairs, and acts on a few per cent: a depth jump
// either way, or (for shadows) exactly one side without a return. Its
// branches per pair cost more than the pass's memory; the screen is
// branch-free over contiguous z values (GCC vectorises it) and the test then
// runs only on the flagged pairs, in the same order: the same output.
//
// Contract: a pair the test could act on is always flagged (a superset):
//   (a) exactly one of z, zo is NaN: flagged exactly;
//   (b) zo - z > jump z^2 or z - zo > jump zo^2 (the test's jumps): then
//       |zo - z| > kSlack jump min(z, zo)^2. With jump >= 0 every rounded
//       step of the right side is at most the test's own (multiplying by
//       kSlack <= 1 first, each float operation monotonic), so no rounding
//       or contraction can drop a pair the test would take. The caller runs
//       every pair for jump < 0 (or NaN).
// z points at the z of the chunk's first pixel, stride 3 floats (packed
// xyz); below = offset in pixels of the row below (0: no row below).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace travd::drop_screen {

inline constexpr std::size_t kChunk = 256;
inline constexpr std::uint8_t kRight = 1;  // the pair (u, u + 1)
inline constexpr std::uint8_t kBelow = 2;  // the pair (u, u + width)
inline constexpr float kSlack = 0.99f;

inline bool candidate(float z, float zo, float scaled_jump) {
  const float lo = z < zo ? z : zo;
  const bool jump = std::fabs(zo - z) > scaled_jump * lo * lo;  // false when either is NaN
  return jump | ((z != z) != (zo != zo));
}

// flags[k], k < n: kRight when k < n_right and (k, k + 1) is a candidate,
// kBelow when below > 0 and (k, k + below) is.
inline void flag_pairs(const float* z, std::size_t n, std::size_t n_right, std::size_t below, float jump,
                       std::uint8_t* flags) {
  const float s = kSlack * jump;
  for (std::size_t k = 0; k < n_right; ++k) flags[k] = candidate(z[3 * k], z[3 * k + 3], s) ? kRight : 0;
  for (std::size_t k = n_right; k < n; ++k) flags[k] = 0;
  if (below == 0) return;
  const float* zb = z + 3 * below;
  for (std::size_t k = 0; k < n; ++k) {
    flags[k] = static_cast<std::uint8_t>(flags[k] | (candidate(z[3 * k], zb[3 * k], s) ? kBelow : 0));
  }
}

}  // namespace travd::drop_screen
