// Internal to the normals stage's AVX2 kernel (normals_avx2.cpp, also built
// as normals_avx512vl.cpp): the evaluation of one output row's windows once
// the integral rows it needs are in the ring. Per row: every window
// (output_row), only the even columns' (output_lattice_row: 8 windows of 16
// pixels side by side, the odd columns taking the normal left of them), or
// none (copy_row: the normals of the row above), as KernelView's
// evaluate_every_nth_row / _column ask.
//
// Contract: as normals_avx2_simd.hpp (include only from that kernel's
// translation unit; internal linkage, nothing from Eigen or std); the same
// operations in the same order as the scalar kernel wherever validity is
// decided, so the masks stay identical.
#pragma once

#include <immintrin.h>

#include <cstddef>

#include "normals/normals_avx2_eigen.hpp"
#include "normals/normals_avx2_simd.hpp"
#include "normals/normals_avx2_window_sums.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

class WindowRows {
  using RowWindows = WindowSums::RowWindows;
  using Quad = WindowSums::Quad;

 public:
  WindowRows(const KernelView& view, const KernelFrame& frame) : k_(view), f_(frame), sums_(view) {}

  // Points and normals of image row v; needs integral rows v - k .. v + k + 1.
  void output(int v) const {
    if (v % k_.evaluate_every_nth_row != 0) {
      copy_row(v);
    } else if (k_.evaluate_every_nth_column == 2) {
      output_lattice_row(v);
    } else {
      output_row(v);
    }
  }

 private:
  // Every window of row v. The last group overlaps the previous one when
  // w % 8 != 0; recomputing a pixel writes the same values, so that is harmless.
  void output_row(int v) const {
    const RowWindows wins = sums_.row_windows(v);
    const int w = k_.width_px;
    for (int g = 0; g < w; g += 8) output_group8(wins, v, g + 8 <= w ? g : w - 8);
  }

  // Points and normals of pixels u..u+7 of row v, every window evaluated.
  TRAVD_INLINE void output_group8(const RowWindows& wins, int v, int u) const {
    const __m256 row_yf = _mm256_set1_ps(k_.row_yf[v]);
    const __m256 nan = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fc00000));
    const __m256 z8 = _mm256_loadu_ps(f_.depth_m + static_cast<Index>(v) * k_.width_px + u);
    const __m256 valid8 = has_depth8(k_, z8);
    const Index out = 3 * (static_cast<Index>(v) * k_.width_px + u);
    if (_mm256_movemask_ps(valid8) == 0) {  // no depth at all: skip the window work
      store_xyz8(f_.normals + out, nan, nan, nan);
      store_xyz8(f_.points_m + out, nan, nan, nan);
      return;
    }
    const Quad lo = sums_.covariance4(wins, v, u, _mm256_castps256_ps128(z8));
    const Quad hi = sums_.covariance4(wins, v, u + 4, _mm256_extractf128_ps(z8, 1));

    const Sym3 cov{_mm256_set_m128(hi.cov[0], lo.cov[0]), _mm256_set_m128(hi.cov[1], lo.cov[1]),
                   _mm256_set_m128(hi.cov[2], lo.cov[2]), _mm256_set_m128(hi.cov[3], lo.cov[3]),
                   _mm256_set_m128(hi.cov[4], lo.cov[4]), _mm256_set_m128(hi.cov[5], lo.cov[5])};
    const __m256 ok8 =
        _mm256_and_ps(valid8, _mm256_cmp_ps(_mm256_set_m128(hi.ok, lo.ok), _mm256_set1_ps(0.5f), _CMP_GT_OQ));
    store_xyz8(f_.points_m + out, _mm256_blendv_ps(nan, _mm256_set_m128(hi.px, lo.px), valid8),
               _mm256_blendv_ps(nan, _mm256_set_m128(hi.py, lo.py), valid8), _mm256_blendv_ps(nan, z8, valid8));
    // Depth but no valid window in all eight (holes, depth edges, the image
    // border): the eigen step would only be masked to NaN below, so skip it.
    if (_mm256_movemask_ps(ok8) == 0) {
      store_xyz8(f_.normals + out, nan, nan, nan);
      return;
    }
    __m256 nx;
    __m256 ny;
    __m256 nz;
    smallest_eigenvector(cov, nx, ny, nz);
    store_oriented(out, u, z8, row_yf, ok8, nx, ny, nz);
  }

  // Row v with only its even columns' windows evaluated: 16 pixels per step,
  // the 8 even ones' windows side by side; an odd column takes the normal of
  // the even pixel left of it. The last w % 16 pixels run output_group8 and
  // then the same rule one pixel at a time (copy_left).
  void output_lattice_row(int v) const {
    const RowWindows wins = sums_.row_windows(v);
    const int w = k_.width_px;
    const __m256 row_yf = _mm256_set1_ps(k_.row_yf[v]);
    const __m256 nan = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fc00000));
    const float* depth_row = f_.depth_m + static_cast<Index>(v) * w;
    int g = 0;
    for (; g + 16 <= w; g += 16) {
      const __m256 za = _mm256_loadu_ps(depth_row + g);
      const __m256 zb = _mm256_loadu_ps(depth_row + g + 8);
      const __m256 valid_a = has_depth8(k_, za);
      const __m256 valid_b = has_depth8(k_, zb);
      const Index out = 3 * (static_cast<Index>(v) * w + g);
      store_points8(out, v, g, za, valid_a);
      store_points8(out + 24, v, g + 8, zb, valid_b);
      // Depths of columns g, g + 2, ..., g + 14.
      const __m256 even = _mm256_castpd_ps(_mm256_permute4x64_pd(
          _mm256_castps_pd(_mm256_shuffle_ps(za, zb, _MM_SHUFFLE(2, 0, 2, 0))), _MM_SHUFFLE(3, 1, 2, 0)));
      const __m256 valid_even = has_depth8(k_, even);
      if (_mm256_movemask_ps(valid_even) == 0) {
        store_xyz8(f_.normals + out, nan, nan, nan);
        store_xyz8(f_.normals + out + 24, nan, nan, nan);
        continue;
      }
      const Quad lo = sums_.covariance4<2>(wins, v, g, _mm256_castps256_ps128(even));
      const Quad hi = sums_.covariance4<2>(wins, v, g + 8, _mm256_extractf128_ps(even, 1));
      const __m256 ok_even =
          _mm256_and_ps(valid_even, _mm256_cmp_ps(_mm256_set_m128(hi.ok, lo.ok), _mm256_set1_ps(0.5f), _CMP_GT_OQ));
      if (_mm256_movemask_ps(ok_even) == 0) {
        store_xyz8(f_.normals + out, nan, nan, nan);
        store_xyz8(f_.normals + out + 24, nan, nan, nan);
        continue;
      }
      const Sym3 cov{_mm256_set_m128(hi.cov[0], lo.cov[0]), _mm256_set_m128(hi.cov[1], lo.cov[1]),
                     _mm256_set_m128(hi.cov[2], lo.cov[2]), _mm256_set_m128(hi.cov[3], lo.cov[3]),
                     _mm256_set_m128(hi.cov[4], lo.cov[4]), _mm256_set_m128(hi.cov[5], lo.cov[5])};
      __m256 nx;
      __m256 ny;
      __m256 nz;
      smallest_eigenvector(cov, nx, ny, nz);
      // Each even pixel's result for itself and the odd pixel right of it.
      const __m256i first_half = _mm256_setr_epi32(0, 0, 1, 1, 2, 2, 3, 3);
      const __m256i second_half = _mm256_setr_epi32(4, 4, 5, 5, 6, 6, 7, 7);
      const auto spread_a = [&](__m256 x) TRAVD_LAMBDA_INLINE { return _mm256_permutevar8x32_ps(x, first_half); };
      const auto spread_b = [&](__m256 x) TRAVD_LAMBDA_INLINE { return _mm256_permutevar8x32_ps(x, second_half); };
      store_oriented(out, g, za, row_yf, _mm256_and_ps(valid_a, spread_a(ok_even)), spread_a(nx), spread_a(ny),
                     spread_a(nz));
      store_oriented(out + 24, g + 8, zb, row_yf, _mm256_and_ps(valid_b, spread_b(ok_even)), spread_b(nx), spread_b(ny),
                     spread_b(nz));
    }
    if (g == w) return;
    const int tail = min_int(g, w - 8);
    for (int t = g; t < w; t += 8) output_group8(wins, v, t + 8 <= w ? t : w - 8);
    for (int u = tail | 1; u < w; u += 2) copy_left(v, u);
  }

  // One odd-column pixel of a lattice row: the normal of the pixel left of it
  // where both hold depth and that normal is valid, turned as store_oriented
  // turns (in float, without its fused multiply-adds), else NaN.
  void copy_left(int v, int u) const {
    const Index px = static_cast<Index>(v) * k_.width_px + u;
    const float z = f_.depth_m[px];
    float* normal = f_.normals + 3 * px;
    const float* left = normal - 3;
    const bool depth = z >= k_.min_depth_f && z <= k_.max_depth_f;
    if (!depth || left[0] != left[0]) {  // NOLINT(misc-redundant-expression): NaN test without <cmath>
      normal[0] = normal[1] = normal[2] = __builtin_nanf("");
      return;
    }
    const float dot = left[0] * (k_.col_xf[u] * z) + left[1] * (k_.row_yf[v] * z) + left[2] * z;
    const float sign = dot > 0.0f ? -1.0f : 1.0f;
    for (int i = 0; i < 3; ++i) normal[i] = sign * left[i];
  }

  // Points of pixels u..u+7 of row v (NaN where valid8 is clear).
  TRAVD_INLINE void store_points8(Index out, int v, int u, __m256 z8, __m256 valid8) const {
    const __m256 nan = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fc00000));
    __m128 px_lo, py_lo, px_hi, py_hi;
    point_xy4(k_, v, u, _mm256_cvtps_pd(_mm256_castps256_ps128(z8)), px_lo, py_lo);
    point_xy4(k_, v, u + 4, _mm256_cvtps_pd(_mm256_extractf128_ps(z8, 1)), px_hi, py_hi);
    store_xyz8(f_.points_m + out, _mm256_blendv_ps(nan, _mm256_set_m128(px_hi, px_lo), valid8),
               _mm256_blendv_ps(nan, _mm256_set_m128(py_hi, py_lo), valid8), _mm256_blendv_ps(nan, z8, valid8));
  }

  // Eight normals turned towards the camera (n . p < 0, p from the depths z8
  // at columns u..u+7), NaN where ok8 is clear, stored at out.
  TRAVD_INLINE void store_oriented(Index out, int u, __m256 z8, __m256 row_yf, __m256 ok8, __m256 nx, __m256 ny,
                                   __m256 nz) const {
    const __m256 nan = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fc00000));
    const __m256 ox = _mm256_mul_ps(_mm256_loadu_ps(k_.col_xf + u), z8);
    const __m256 oy = _mm256_mul_ps(row_yf, z8);
    const __m256 dot = _mm256_fmadd_ps(nx, ox, _mm256_fmadd_ps(ny, oy, _mm256_mul_ps(nz, z8)));
    const __m256 flip = _mm256_and_ps(_mm256_cmp_ps(dot, _mm256_setzero_ps(), _CMP_GT_OQ), _mm256_set1_ps(-0.0f));
    store_xyz8(f_.normals + out, _mm256_blendv_ps(nan, _mm256_xor_ps(nx, flip), ok8),
               _mm256_blendv_ps(nan, _mm256_xor_ps(ny, flip), ok8),
               _mm256_blendv_ps(nan, _mm256_xor_ps(nz, flip), ok8));
  }

  // A row whose windows are not evaluated (KernelView::evaluate_every_nth_row):
  // points as in output_row, normals those of the row above where both pixels
  // hold depth and that normal is valid.
  void copy_row(int v) const {
    const int w = k_.width_px;
    const float* depth_row = f_.depth_m + static_cast<Index>(v) * w;
    const __m256 row_yf = _mm256_set1_ps(k_.row_yf[v]);
    for (int g = 0; g < w; g += 8) {
      const int u = g + 8 <= w ? g : w - 8;
      const __m256 z8 = _mm256_loadu_ps(depth_row + u);
      const __m256 valid8 = has_depth8(k_, z8);
      const Index out = 3 * (static_cast<Index>(v) * w + u);
      store_points8(out, v, u, z8, valid8);
      __m256 nx, ny, nz;
      load_xyz8(f_.normals + out - 3 * static_cast<Index>(w), nx, ny, nz);
      const __m256 ok8 = _mm256_and_ps(valid8, _mm256_cmp_ps(nx, nx, _CMP_ORD_Q));
      store_oriented(out, u, z8, row_yf, ok8, nx, ny, nz);
    }
  }

  const KernelView& k_;
  const KernelFrame& f_;
  const WindowSums sums_;
};

}  // namespace
}  // namespace travd::normals_detail
