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
    const Index first_doubles = k_.ring_row_entries * kSimdEntryDoubles;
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
    const double* prev = ring_slot(k_, r);
    double* out = ring_slot(k_, r + 1);
    const __m128 min_depth = _mm_set1_ps(k_.min_depth_f);
    const __m128 max_depth = _mm_set1_ps(k_.max_depth_f);
    const __m256d row_yq = _mm256_set1_pd(k_.row_yq[r]);
    const __m256d inv_quantum = _mm256_set1_pd(8192.0);
    Prefix acc{_mm256_setzero_pd(), _mm_setzero_pd(), _mm_setzero_si128()};
    for (int u = 0; u < k_.width_px; u += 4) {
      const __m128 zf = _mm_loadu_ps(depth_row + u);
      const __m128 valid_f = _mm_and_ps(_mm_cmp_ps(zf, min_depth, _CMP_GE_OQ), _mm_cmp_ps(zf, max_depth, _CMP_LE_OQ));
      const __m256d valid = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_castps_si128(valid_f)));
      const __m256d zd = _mm256_cvtps_pd(zf);
      const __m256d x = _mm256_and_pd(round_half_even(_mm256_mul_pd(_mm256_loadu_pd(k_.col_xq + u), zd)), valid);
      const __m256d y = _mm256_and_pd(round_half_even(_mm256_mul_pd(row_yq, zd)), valid);
      const __m256d z = _mm256_and_pd(round_half_even(_mm256_mul_pd(zd, inv_quantum)), valid);
      __m256d xx = _mm256_mul_pd(x, x);
      __m256d xy = _mm256_mul_pd(x, y);
      __m256d xz = _mm256_mul_pd(x, z);
      __m256d yy = _mm256_mul_pd(y, y);
      const __m256d yz = _mm256_mul_pd(y, z);
      const __m256d zz = _mm256_mul_pd(z, z);
      // x, y, z are integers below 2^17 in magnitude: the conversions are exact.
      __m128i ix = _mm256_cvtpd_epi32(x);
      __m128i iy = _mm256_cvtpd_epi32(y);
      __m128i iz = _mm256_cvtpd_epi32(z);
      __m128i ic = _mm_add_epi32(_mm_and_si128(_mm_castps_si128(valid_f), _mm_set1_epi32(1)),
                                 _mm_slli_epi32(_mm_cvttps_epi32(_mm_loadu_ps(k_.edge_row + u)), 12));
      static_assert(kSimdEdgeWeight == 1 << 12);
      transpose4(xx, xy, xz, yy);
      transpose4(ix, iy, iz, ic);
      const __m256d yz_zz_02 = _mm256_unpacklo_pd(yz, zz);  // yz0 zz0 yz2 zz2
      const __m256d yz_zz_13 = _mm256_unpackhi_pd(yz, zz);
      double* at = out + static_cast<Index>(u + 1) * kSimdEntryDoubles;
      const double* above = prev + static_cast<Index>(u + 1) * kSimdEntryDoubles;
      accumulate(above, at, xx, _mm256_castpd256_pd128(yz_zz_02), ix, acc);
      accumulate(above + kSimdEntryDoubles, at + kSimdEntryDoubles, xy, _mm256_castpd256_pd128(yz_zz_13), iy, acc);
      accumulate(above + 2 * kSimdEntryDoubles, at + 2 * kSimdEntryDoubles, xz, _mm256_extractf128_pd(yz_zz_02, 1), iz,
                 acc);
      accumulate(above + 3 * kSimdEntryDoubles, at + 3 * kSimdEntryDoubles, yy, _mm256_extractf128_pd(yz_zz_13, 1), ic,
                 acc);
    }
    // The right pad repeats entry w, so output_row may read columns past w.
    const double* last = out + static_cast<Index>(k_.width_px) * kSimdEntryDoubles;
    const __m256d e0 = _mm256_load_pd(last);
    const __m256d e1 = _mm256_load_pd(last + 4);
    for (int j = 1; j <= kRingPadEntries; ++j) {
      double* pad = out + static_cast<Index>(k_.width_px + j) * kSimdEntryDoubles;
      _mm256_store_pd(pad, e0);
      _mm256_store_pd(pad + 4, e1);
    }
  }

  // The running prefix of an integral row being built.
  struct Prefix {
    __m256d s0;  // xx xy xz yy
    __m128d s1;  // yz zz
    __m128i p;   // x y z c, modulo 2^32
  };

  // One pixel's entry into the running row prefix, plus the integral row above.
  TRAVD_INLINE static void accumulate(const double* above, double* at, __m256d s0, __m128d s1, __m128i p,
                                      Prefix& acc) {
    acc.s0 = _mm256_add_pd(acc.s0, s0);
    acc.s1 = _mm_add_pd(acc.s1, s1);
    acc.p = _mm_add_epi32(acc.p, p);
    _mm256_store_pd(at, _mm256_add_pd(_mm256_load_pd(above), acc.s0));
    _mm_store_pd(at + 4, _mm_add_pd(_mm_load_pd(above + 4), acc.s1));
    _mm_store_si128(reinterpret_cast<__m128i*>(at + 6),
                    _mm_add_epi32(_mm_load_si128(reinterpret_cast<const __m128i*>(above + 6)), acc.p));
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
