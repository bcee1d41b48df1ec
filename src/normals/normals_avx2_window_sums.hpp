// Internal to the normals stage's AVX2 kernel (normals_avx2.cpp, also built
// as normals_avx512vl.cpp): the window sums of 4 pixels of an output row, from
// the integral rows in the ring, turned into the exact covariance, the
// validity tests and the float covariance the eigen step takes
// (WindowSums::covariance4), and the corner pointers of a row's windows.
//
// Contract: as normals_avx2_simd.hpp (include only from that kernel's
// translation unit; internal linkage, nothing from Eigen or std); the same
// operations in the same order as the scalar kernel wherever validity is
// decided, so the masks stay identical.
#pragma once

#include <immintrin.h>

#include <cstddef>

#include "normals/normals_avx2_simd.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

// x and y of 4 points from their depths (as double), as the scalar kernel forms them.
TRAVD_INLINE void point_xy4(const KernelView& k, int v, int u4, __m256d zd, __m128& px, __m128& py) {
  px = _mm256_cvtpd_ps(_mm256_mul_pd(_mm256_loadu_pd(k.col_x + u4), zd));
  py = _mm256_cvtpd_ps(_mm256_mul_pd(_mm256_set1_pd(k.row_y[v]), zd));
}

class WindowSums {
 public:
  explicit WindowSums(const KernelView& view) : k_(view) {}

  // Per output row and half window k, the four corner entries of the window
  // of pixel 0: columns -k and k + 1 of the top and bottom integral rows.
  // Pixel u's corners are these + u entries. Columns left of 0 and right of w
  // need no clipping: the ring's pads repeat entries 0 and w (see
  // normals_kernel.hpp), which is what clipping to the image would read.
  struct RowWindows {
    const double* top_left[kMaxHalfWindowPx + 1];
    const double* top_right[kMaxHalfWindowPx + 1];
    const double* bottom_left[kMaxHalfWindowPx + 1];
    const double* bottom_right[kMaxHalfWindowPx + 1];
  };

  // Validity and float covariance of 4 pixels starting at column u4.
  struct Quad {
    __m128 cov[6];  // xx xy xz yy yz zz
    __m128 ok;      // 1 where the window passes every test, else 0
    __m128 px;
    __m128 py;
  };

  // Pixels u4 + i * kStep, i = 0..3 (kStep 2: the even columns of a lattice
  // row; their px / py are left unset).
  template <int kStep = 1>
  TRAVD_INLINE Quad covariance4(const RowWindows& wins, int v, int u4, __m128 z4) const {
    const __m256d one = _mm256_set1_pd(1.0);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d zd = _mm256_cvtps_pd(z4);
    Quad quad;
    if constexpr (kStep == 1) point_xy4(k_, v, u4, zd, quad.px, quad.py);

    // Half windows; a pixel without depth gets some in-range value and is
    // masked out at the end (max_pd returns its second operand for NaN).
    __m256d q = _mm256_div_pd(_mm256_set1_pd(k_.half_window_numerator), zd);
    q = _mm256_min_pd(_mm256_max_pd(q, _mm256_set1_pd(k_.min_half_window_px)), _mm256_set1_pd(k_.max_half_window_px));
    const __m128i half = _mm256_cvttpd_epi32(_mm256_add_pd(q, _mm256_set1_pd(0.5)));
    alignas(16) int halves[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(halves), half);

    // The clipped window's area, 4-wide: (columns in the image) x (rows in it).
    const __m128i cols = _mm_add_epi32(_mm_set1_epi32(u4), _mm_setr_epi32(0, kStep, 2 * kStep, 3 * kStep));
    const __m128i first = _mm_max_epi32(_mm_sub_epi32(cols, half), _mm_setzero_si128());
    const __m128i last =
        _mm_min_epi32(_mm_add_epi32(_mm_add_epi32(cols, half), _mm_set1_epi32(1)), _mm_set1_epi32(k_.width_px));
    const __m128i row0 = _mm_max_epi32(_mm_sub_epi32(_mm_set1_epi32(v), half), _mm_setzero_si128());
    const __m128i row1 = _mm_min_epi32(_mm_add_epi32(_mm_set1_epi32(v + 1), half), _mm_set1_epi32(k_.height_px));
    const __m128i areas = _mm_mullo_epi32(_mm_sub_epi32(last, first), _mm_sub_epi32(row1, row0));

    const Index at = static_cast<Index>(u4) * kSimdEntryWords;
    const auto sum = [&](int j, __m256i& s0, __m256i& s1) TRAVD_LAMBDA_INLINE {
      const int k = halves[j];
      const Index o = at + j * kStep * kSimdEntryWords;
      window_sum(wins.top_left[k] + o, wins.top_right[k] + o, wins.bottom_left[k] + o, wins.bottom_right[k] + o, s0,
                 s1);
    };
    __m256i sxx_i, sxy_i, sxz_i, syy_i, syz_i, szz_i, pxy, pzc;
    sum(0, sxx_i, syz_i);
    sum(1, sxy_i, szz_i);
    sum(2, sxz_i, pxy);
    sum(3, syy_i, pzc);
    transpose4(sxx_i, sxy_i, sxz_i, syy_i);
    transpose4(syz_i, szz_i, pxy, pzc);
    const __m256d sxx = int64_to_double(sxx_i);
    const __m256d sxy = int64_to_double(sxy_i);
    const __m256d sxz = int64_to_double(sxz_i);
    const __m256d syy = int64_to_double(syy_i);
    const __m256d syz = int64_to_double(syz_i);
    const __m256d szz = int64_to_double(szz_i);
    // The pair words' low halves into lanes 0..3, high halves into 4..7.
    const __m256i halves_apart = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    const __m256i xy = _mm256_permutevar8x32_epi32(pxy, halves_apart);
    const __m256i zc = _mm256_permutevar8x32_epi32(pzc, halves_apart);
    const __m128i ix = _mm256_castsi256_si128(xy);
    const __m128i iy = _mm_sub_epi32(_mm256_extracti128_si256(xy, 1), _mm_srai_epi32(ix, 31));
    const __m128i ic = _mm256_extracti128_si256(zc, 1);
    // Exact conversions: the window sums are integers below 2^31.
    const __m256d px = _mm256_cvtepi32_pd(ix);
    const __m256d py = _mm256_cvtepi32_pd(iy);
    const __m256d pz = _mm256_cvtepi32_pd(_mm256_castsi256_si128(zc));
    const __m256d n = _mm256_cvtepi32_pd(_mm_and_si128(ic, _mm_set1_epi32(kSimdEdgeWeight - 1)));
    const __m256d no_edge =
        _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_cmplt_epi32(ic, _mm_set1_epi32(kSimdEdgeWeight))));

    // Exact integers (see check_config in normals.cpp): both products are
    // exact, so the fused form gives the scalar kernel's result bit for bit.
    // The tests below that round use the same operations in the same order.
    const __m256d cxx = _mm256_fmsub_pd(n, sxx, _mm256_mul_pd(px, px));
    const __m256d cxy = _mm256_fmsub_pd(n, sxy, _mm256_mul_pd(px, py));
    const __m256d cxz = _mm256_fmsub_pd(n, sxz, _mm256_mul_pd(px, pz));
    const __m256d cyy = _mm256_fmsub_pd(n, syy, _mm256_mul_pd(py, py));
    const __m256d cyz = _mm256_fmsub_pd(n, syz, _mm256_mul_pd(py, pz));
    const __m256d czz = _mm256_fmsub_pd(n, szz, _mm256_mul_pd(pz, pz));
    const __m256d tr = _mm256_add_pd(_mm256_add_pd(cxx, cyy), czz);
    const __m256d m2 = _mm256_add_pd(_mm256_add_pd(_mm256_sub_pd(_mm256_mul_pd(cxx, cyy), _mm256_mul_pd(cxy, cxy)),
                                                   _mm256_sub_pd(_mm256_mul_pd(cxx, czz), _mm256_mul_pd(cxz, cxz))),
                                     _mm256_sub_pd(_mm256_mul_pd(cyy, czz), _mm256_mul_pd(cyz, cyz)));
    const __m256d area = _mm256_cvtepi32_pd(areas);
    const __m256d enough = _mm256_cmp_pd(n, _mm256_mul_pd(_mm256_set1_pd(k_.min_valid_fraction), area), _CMP_GE_OQ);
    const __m256d spread = _mm256_and_pd(
        _mm256_cmp_pd(tr, zero, _CMP_GT_OQ),
        _mm256_cmp_pd(m2, _mm256_mul_pd(_mm256_set1_pd(kMinSpreadRatio), _mm256_mul_pd(tr, tr)), _CMP_GE_OQ));
    quad.ok = _mm256_cvtpd_ps(_mm256_and_pd(_mm256_and_pd(_mm256_and_pd(enough, no_edge), spread), one));
    // Exact in double; float keeps 24 bits of each, plenty for the eigen step.
    quad.cov[0] = _mm256_cvtpd_ps(cxx);
    quad.cov[1] = _mm256_cvtpd_ps(cxy);
    quad.cov[2] = _mm256_cvtpd_ps(cxz);
    quad.cov[3] = _mm256_cvtpd_ps(cyy);
    quad.cov[4] = _mm256_cvtpd_ps(cyz);
    quad.cov[5] = _mm256_cvtpd_ps(czz);
    return quad;
  }

  // The corner entries of row v's windows.
  [[nodiscard]] RowWindows row_windows(int v) const {
    RowWindows wins;
    for (int half = 0; half <= k_.max_half_window_px; ++half) {
      const double* top = ring_slot(k_, max_int(v - half, 0));
      const double* bottom = ring_slot(k_, min_int(v + half + 1, k_.height_px));
      wins.top_left[half] = top - static_cast<Index>(half) * kSimdEntryWords;
      wins.top_right[half] = top + static_cast<Index>(half + 1) * kSimdEntryWords;
      wins.bottom_left[half] = bottom - static_cast<Index>(half) * kSimdEntryWords;
      wins.bottom_right[half] = bottom + static_cast<Index>(half + 1) * kSimdEntryWords;
    }
    return wins;
  }

 private:
  const KernelView& k_;
};

}  // namespace
}  // namespace travd::normals_detail
