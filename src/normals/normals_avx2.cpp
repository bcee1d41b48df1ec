// AVX2 + FMA kernel of the integral-image normals (paper III-B, "packed
// structures": here four doubles, since the sums must stay exact).
//
// Same steps and the same validity decisions as the scalar kernel in
// normals_scalar.cpp (see normals_kernel.hpp); what differs is only how the work is
// laid out:
//   - integral rows are built 4 pixels at a time: the point channels are formed
//     side by side, transposed into one [x y z n][xx xy xz yy][yz zz e 0]
//     entry per pixel, and added into the running row prefix as 3 vectors;
//   - window sums are 12 aligned vector loads per pixel, then 4 pixels are
//     transposed so the exact covariance and the validity tests run 4-wide;
//   - the eigen step runs 8 pixels at a time in float on the exact covariance
//     rounded to float: the smallest eigenvector of C is the dominant one of adj(C)
//     (eigenvalues l2 l3 > l1 l3 >= l1 l2), so squaring adj(C) twice and
//     applying the result to its largest column is power iteration of order 8;
//     the error shrinks as (l1 / l2)^8, with no branches.
//
// Only intrinsics and functions with internal linkage live here (see
// normals_kernel.hpp for why nothing from Eigen or std may be instantiated);
// the vector helpers and the eigen step are in normals_avx2_simd.hpp, the
// evaluation of an output row's windows in normals_avx2_windows.hpp.

#include <immintrin.h>

#include <cstddef>

#include "normals/normals_avx2_simd.hpp"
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
        build_integral_row(built, padded(k_.padded_rows, mid));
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
    // The depth image is read once, row by row, and usually cold: ask for the
    // row kPrefetchRows below while this one is copied.
    if (r + kPrefetchRows < k_.height_px) {
      const char* ahead = reinterpret_cast<const char*>(src + static_cast<Index>(kPrefetchRows) * w);
      for (Index b = 0; b < static_cast<Index>(w) * 4; b += 64) _mm_prefetch(ahead + b, _MM_HINT_T0);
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

  // Image row r -> integral row r + 1. Lanes past the last column read NaN
  // pads, contribute nothing and land in the slot's spare entries.
  void build_integral_row(int r, const float* depth_row) const {
    const __m256i* prev = entries(ring_slot(k_, r));
    __m256i* out = entries(ring_slot(k_, r + 1));
    const __m128 min_depth = _mm_set1_ps(k_.min_depth_f);
    const __m128 max_depth = _mm_set1_ps(k_.max_depth_f);
    const __m256d row_yq = _mm256_set1_pd(k_.row_yq[r]);
    const __m256d inv_quantum = _mm256_set1_pd(8192.0);
    __m256i acc0 = _mm256_setzero_si256();
    __m256i acc1 = _mm256_setzero_si256();
    for (int u = 0; u < k_.width_px; u += 4) {
      const __m128 zf = _mm_loadu_ps(depth_row + u);
      const __m128 valid_f = _mm_and_ps(_mm_cmp_ps(zf, min_depth, _CMP_GE_OQ), _mm_cmp_ps(zf, max_depth, _CMP_LE_OQ));
      const __m256i valid = _mm256_cvtepi32_epi64(_mm_castps_si128(valid_f));
      const __m256d zd = _mm256_cvtps_pd(zf);
      const __m256i x = quantised(_mm256_mul_pd(_mm256_loadu_pd(k_.col_xq + u), zd), valid);
      const __m256i y = quantised(_mm256_mul_pd(row_yq, zd), valid);
      const __m256i z = quantised(_mm256_mul_pd(zd, inv_quantum), valid);
      // |x|, |y|, |z| < 2^31: the signed 32 x 32 -> 64-bit products are exact.
      __m256i xx = _mm256_mul_epi32(x, x);
      __m256i xy = _mm256_mul_epi32(x, y);
      __m256i xz = _mm256_mul_epi32(x, z);
      __m256i yy = _mm256_mul_epi32(y, y);
      __m256i yz = _mm256_mul_epi32(y, z);
      __m256i zz = _mm256_mul_epi32(z, z);
      const __m256i edges = _mm256_cvtepi32_epi64(_mm_cvttps_epi32(_mm_loadu_ps(k_.edge_row + u)));
      const __m256i c = _mm256_add_epi64(_mm256_and_si256(valid, _mm256_set1_epi64x(1)),
                                         _mm256_slli_epi64(edges, kSimdEdgeShift));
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
    // The right pad repeats entry w, so output_row may read columns past w.
    const __m256i* last = out + 2 * static_cast<Index>(k_.width_px);
    const __m256i e0 = _mm256_load_si256(last);
    const __m256i e1 = _mm256_load_si256(last + 1);
    for (int j = 1; j <= kRingPadEntries; ++j) {
      __m256i* pad = out + 2 * static_cast<Index>(k_.width_px + j);
      _mm256_store_si256(pad, e0);
      _mm256_store_si256(pad + 1, e1);
    }
  }

  // An entry as two vectors of four int64 (normals_kernel.hpp, kSimdEntryWords).
  static __m256i* entries(double* slot) { return reinterpret_cast<__m256i*>(slot); }
  static const __m256i* entries(const double* slot) { return reinterpret_cast<const __m256i*>(slot); }

  // round_half_even(v) as int64 where valid, else 0: the scalar kernel's
  // (v + 1.5 * 2^52) - 1.5 * 2^52, whose bits before the subtraction are those
  // of 1.5 * 2^52 plus the rounded integer (|v| < 2^51).
  TRAVD_INLINE static __m256i quantised(__m256d v, __m256i valid) {
    const __m256i rounded = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(v, _mm256_set1_pd(kRoundingShift))),
                                             _mm256_set1_epi64x(kRoundingShiftBits));
    return _mm256_and_si256(rounded, valid);
  }

  // One pixel's entry into the running row prefix, plus the integral row above.
  TRAVD_INLINE static void accumulate(const __m256i* above, __m256i* at, __m256i e0, __m256i e1, __m256i& acc0,
                                      __m256i& acc1) {
    acc0 = _mm256_add_epi64(acc0, e0);
    acc1 = _mm256_add_epi64(acc1, e1);
    _mm256_store_si256(at, _mm256_add_epi64(_mm256_load_si256(above), acc0));
    _mm256_store_si256(at + 1, _mm256_add_epi64(_mm256_load_si256(above + 1), acc1));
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
