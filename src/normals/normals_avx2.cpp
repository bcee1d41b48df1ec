// AVX2 + FMA kernel of the integral-image normals (paper III-B, "packed
// structures": here four 64-bit integers, since the sums must stay exact).
//
// Same steps and the same validity decisions as the scalar kernel in
// normals_scalar.cpp (see normals_kernel.hpp); what differs is only how the work is
// laid out:
//   - integral rows are built 4 pixels at a time: the point channels are formed
//     side by side as int64, transposed into one 64-byte entry per pixel
//     [xx xy xz yy][yz zz x+2^32y z+2^32c] and added into the running row
//     prefix as 2 vectors (normals_avx2_integral.hpp);
//   - window sums are 8 aligned vector loads per pixel, then 4 pixels are
//     transposed so the exact covariance and the validity tests run 4-wide
//     (normals_avx2_window_sums.hpp);
//   - the eigen step runs 8 pixels at a time in float on the exact covariance
//     rounded to float, by power iteration on adj(C) (normals_avx2_eigen.hpp).
//
// Only intrinsics and functions with internal linkage live here (see
// normals_kernel.hpp for why nothing from Eigen or std may be instantiated);
// the vector helpers are in normals_avx2_simd.hpp, the evaluation of an output
// row's windows in normals_avx2_windows.hpp.

#include <immintrin.h>

#include <cstddef>

#include "normals/normals_avx2_integral.hpp"
#include "normals/normals_avx2_simd.hpp"
#include "normals/normals_avx2_window_sums.hpp"
#include "normals/normals_avx2_windows.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

class Avx2Kernel {
 public:
  Avx2Kernel(const KernelView& view, const KernelFrame& frame) : k_(view), f_(frame), rows_(view, frame) {}

  void run() {
    double* first = ring_slot(k_, 0);
    const Index first_doubles = k_.ring_row_entries * kSimdEntryWords;
    for (Index i = 0; i < first_doubles; i += 4) _mm256_store_pd(first + i, _mm256_setzero_pd());

    // Padded depth rows r and r + 1 around the integral row being built, and
    // the down-neighbour jumps of rows r - 1 (none for r = 0) and r.
    int mid = 0;
    int down = 1;
    int jumps_above = 1;
    int jumps_below = 2;
    load_row(padded(k_.padded_rows, mid), 0);
    load_row(padded(k_.padded_rows, down), 1);
    float* above = padded(k_.jump_rows, jumps_above);
    for (int u = 0; u < k_.width_px; u += 8) _mm256_storeu_ps(above + u, _mm256_setzero_ps());
    int built = 0;
    for (int v = 0; v < k_.height_px; ++v) {
      const int needed = min_int(v + k_.max_half_window_px + 1, k_.height_px);
      while (built < needed) {
        edge_flags(padded(k_.padded_rows, mid), padded(k_.padded_rows, down), padded(k_.jump_rows, jumps_above),
                   padded(k_.jump_rows, jumps_below));
        build_integral_row(k_, built, padded(k_.padded_rows, mid));
        const int t = jumps_above;
        jumps_above = jumps_below;
        jumps_below = t;
        const int recycled = mid;
        mid = down;
        down = recycled;
        load_row(padded(k_.padded_rows, down), built + 2);
        ++built;
      }
      rows_.output(v);
    }
  }

 private:
  [[nodiscard]] float* padded(float* rows, int row) const {
    return rows + static_cast<Index>(row) * k_.padded_row_floats + kRowPadFloats;
  }
  [[nodiscard]] __m256 jumps(__m256 a, __m256 b, __m256 a_valid, __m256 b_valid) const {
    const __m256 diff = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), _mm256_sub_ps(a, b));
    const __m256 m = _mm256_min_ps(a, b);
    const __m256 limit = _mm256_mul_ps(_mm256_set1_ps(k_.jump_per_m2), _mm256_mul_ps(m, m));
    return _mm256_and_ps(_mm256_and_ps(a_valid, b_valid), _mm256_cmp_ps(diff, limit, _CMP_GT_OQ));
  }

  // Copies image row r into a padded buffer; rows outside the image are NaN
  // (no depth). The pads themselves are NaN from construction and never written.
  void load_row(float* dst, int r) const {
    const int w = k_.width_px;
    if (r < 0 || r >= k_.height_px) {
      const __m256 nan = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fc00000));
      int u = 0;
      for (; u + 8 <= w; u += 8) _mm256_storeu_ps(dst + u, nan);
      for (; u < w; ++u) dst[u] = _mm256_cvtss_f32(nan);
      return;
    }
    const float* src = f_.depth_m + static_cast<Index>(r) * w;
    // The depth image is read once, row by row, and usually cold:
    // ask for the row kPrefetchRows below while this one is copied.
    if (r + kPrefetchRows < k_.height_px) {
      const char* ahead = reinterpret_cast<const char*>(src + static_cast<Index>(kPrefetchRows) * w);
      for (Index b = 0; b < 4 * static_cast<Index>(w); b += 64) _mm_prefetch(ahead + b, _MM_HINT_T0);
    }
    int u = 0;
    for (; u + 8 <= w; u += 8) _mm256_storeu_ps(dst + u, _mm256_loadu_ps(src + u));
    for (; u < w; ++u) dst[u] = src[u];
  }

  // Edge flags of row `mid`: each jump to the right and down neighbour is
  // computed once and shared by the two pixels it separates. Writes the
  // down-jumps of this row into `below` (the next row's `above`).
  void edge_flags(const float* mid, const float* down, const float* above, float* below) const {
    const __m256 one = _mm256_set1_ps(1.0f);
    float* right = k_.jump_rows + kRowPadFloats;  // row 0 of jump_rows: right-neighbour jumps
    for (int u = 0; u < k_.width_px; u += 8) {
      const __m256 c = _mm256_loadu_ps(mid + u);
      const __m256 r = _mm256_loadu_ps(mid + u + 1);
      const __m256 b = _mm256_loadu_ps(down + u);
      const __m256 vc = has_depth8(k_, c);
      _mm256_storeu_ps(right + u, _mm256_and_ps(jumps(c, r, vc, has_depth8(k_, r)), one));
      _mm256_storeu_ps(below + u, _mm256_and_ps(jumps(c, b, vc, has_depth8(k_, b)), one));
    }
    for (int u = 0; u < k_.width_px; u += 8) {
      const __m256 edge = _mm256_or_ps(_mm256_or_ps(_mm256_loadu_ps(right + u), _mm256_loadu_ps(right + u - 1)),
                                       _mm256_or_ps(_mm256_loadu_ps(above + u), _mm256_loadu_ps(below + u)));
      _mm256_storeu_ps(k_.edge_row + u, edge);
    }
  }

  static constexpr int kPrefetchRows = 4;

  const KernelView& k_;
  const KernelFrame& f_;
  const WindowRows rows_;
};

}  // namespace

// normals_avx512vl.cpp builds this file again under another name.
#ifndef TRAVD_NORMALS_KERNEL_ENTRY
#define TRAVD_NORMALS_KERNEL_ENTRY compute_normals_avx2
#endif
void TRAVD_NORMALS_KERNEL_ENTRY(const KernelView& view, const KernelFrame& frame) { Avx2Kernel(view, frame).run(); }

}  // namespace travd::normals_detail
