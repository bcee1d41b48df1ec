// Internal to the grid stage: the cell key of every point, the per-point step
// that dominated SparseGrid::build, as a scalar reference (cell_keys.cpp) and
// an AVX2 kernel (cell_keys_avx2.cpp) that computes eight points at a time,
// also built for AVX-512VL (cell_keys_avx512vl.cpp).
//
// Purpose: for `count` points and normals (packed xyz floats), write
//   keys[i]  the packed cell key of point i moved into the map frame, or
//            kNoCell when it has no cell (non-finite, or beyond the keys);
//            kNoCell too when the footprint skip below drops it;
//   bit i % 64 of has_cell[i / 64]   set iff keys[i] != kNoCell;
//   bit i % 64 of normal_ok[i / 64]  set iff every coordinate of normal i is
//            finite; bits from count on are zero.
// The bit masks let SparseGrid skip the pixels without a point in bulk; it
// adds the points to their cells in pixel order (the sums, and so the maps,
// are those of the per-point loop this replaced).
//
// The key of point p, computed by both kernels with the same IEEE float
// operations in the same order (the target is built with -ffp-contract=off):
//   q_r = R[r][0] p_x + (R[r][1] p_y + R[r][2] p_z) + t_r   (q = p without transform)
//         -- the association of Eigen's Matrix3f * Vector3f, which this
//         replaced, so every point keeps its cell bit for bit;
//   s_r = q_r * inv_cell;
//   no cell unless |s_r| < kMaxIndexF for r = x, y, z (false for NaN). A
//   non-finite p needs no test of its own: every q_r multiplies every
//   coordinate of p, and inf or NaN times anything is not finite;
//   i_r = floor(s_r), key = u(i_x) << 42 | u(i_y) << 21 | u(i_z) with
//   u(i) = i + kIndexBias, in [1, 2^21 - 2]: so a key is never kNoCell (0).
//
// The footprint skip (KeyTransform::skip_min_rows > 0 and the caller's
// `skippable` mask): a point whose bit is set in skippable (SparseGrid sets
// the points of odd image rows) is dropped -- key kNoCell, no has_cell bit --
// when its surface spans at least skip_min_rows image rows per cell, i.e.
//   cell_m f |n.p| / |p|^2 >= skip_min_rows, tested as
//   |n_x p_x + (n_y p_y + n_z p_z)| * skip_scale >= (p_x p_x + (p_y p_y + p_z p_z)) * skip_min_rows
// with skip_scale = float(cell_m * f), p the input point (it must be
// relative to the camera: the camera frame) and n its normal; never when a
// coordinate of n is not finite (ordered >=: NaN fails). A cell the surface
// crosses in >= 4 rows still gets >= 2 rows' points from the even rows.
//
// Contract: all kernels give identical keys and flags for every input, NaN
// and infinities included (tests/grid/test_cell_keys.cpp). Plain data only:
// the AVX2 translation unit is built with -mavx2 -mfma, and any inline
// function or template it shared with the rest of the build could be kept by
// the linker in its AVX2 form for everybody (see normals/normals_kernel.hpp).
#pragma once

#include <cstddef>
#include <cstdint>

namespace travd::grid_detail {

// Cell indices are packed into 21 bits each (kMaxCellIndex = 2^20 - 1).
inline constexpr int kIndexBits = 21;
inline constexpr std::int32_t kIndexBias = 1 << (kIndexBits - 1);
inline constexpr float kMaxIndexF = static_cast<float>(kIndexBias - 1);
inline constexpr std::uint64_t kNoCell = 0;

// The key of cell (ix, iy, iz), each |index| <= 2^20 - 1, and back (field 0 =
// iz, 1 = iy, 2 = ix). Baseline code only: cell_keys_avx2.cpp computes the
// same key in lanes and must not call these (see the contract above).
constexpr std::uint64_t pack_cell_key(std::int32_t ix, std::int32_t iy, std::int32_t iz) {
  const auto u = [](std::int32_t v) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(v + kIndexBias)); };
  return (u(ix) << (2 * kIndexBits)) | (u(iy) << kIndexBits) | u(iz);
}
constexpr std::int32_t unpack_cell_index(std::uint64_t key, int field) {
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kIndexBits) - 1;
  return static_cast<std::int32_t>((key >> (field * kIndexBits)) & kMask) - kIndexBias;
}

struct KeyTransform {
  bool transform = false;  // false: points are in the map frame already
  float rotation[3][3] = {};  // camera to map, row-major
  float translation[3] = {};
  float inv_cell = 0.0f;  // float(1 / cell_m)
  float skip_min_rows = 0.0f;  // footprint skip threshold in rows, 0 = off
  float skip_scale = 0.0f;     // float(cell_m * focal length in px)
};

struct KeyBlock {
  std::uint64_t* keys;       // count entries
  std::uint64_t* has_cell;   // (count + 63) / 64 words
  std::uint64_t* normal_ok;  // (count + 63) / 64 words
};

// skippable: (count + 63) / 64 words, the points the footprint skip may drop
// (bits from count on are ignored), or nullptr for none.
void cell_keys_scalar(const KeyTransform& t, const float* points, const float* normals, std::size_t count,
                      const std::uint64_t* skippable, const KeyBlock& out);

// Defined in cell_keys_avx2.cpp; call only when the CPU has AVX2 and FMA.
void cell_keys_avx2(const KeyTransform& t, const float* points, const float* normals, std::size_t count,
                    const std::uint64_t* skippable, const KeyBlock& out);

// The same source built for AVX-512 F/VL/DQ/BW (cell_keys_avx512vl.cpp): 32
// vector registers, sixteen points per step in 512-bit vectors
// (cell_keys_zmm.hpp). Call only when cpu_has_avx512vl().
void cell_keys_avx512vl(const KeyTransform& t, const float* points, const float* normals, std::size_t count,
                        const std::uint64_t* skippable, const KeyBlock& out);

}  // namespace travd::grid_detail
