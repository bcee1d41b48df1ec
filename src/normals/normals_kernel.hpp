// Internal to the normals stage: the plain-data view of an estimator that the
// scalar kernel (normals_scalar.cpp) and the AVX2 kernel (normals_avx2.cpp) share.
//
// Why plain data: normals_avx2.cpp is compiled with -mavx2 -mfma. Any inline
// function or template it instantiates (Eigen, std::vector, std::min...) is a
// weak symbol the linker may pick for the baseline translation units too, which
// would put AVX2 instructions on the path of a CPU without them. So this header
// holds only PODs, constants and function declarations, and the AVX2 TU
// includes nothing but <immintrin.h>, <cstddef>, this and core/inline_hints.hpp
// (macros only).
//
// Both kernels must produce bit-identical points, quantised coordinates, edge
// flags and validity masks; every quantity that decides validity is therefore
// defined here once (in words) and computed with the same IEEE operations in
// the same order in both files (the target is built with -ffp-contract=off so
// the compiler cannot fuse a multiply-add in one kernel and not the other).
#pragma once

#include <cstddef>

namespace travd::normals_detail {

// One integral-image entry: three packed groups of four doubles,
//   [x, y, z, n] [xx, xy, xz, yy] [yz, zz, edges, 0]
// with x, y, z quantised to kPointQuantumM, n the count of valid pixels and
// edges the count of discontinuity pixels; all values are exact integers.
inline constexpr int kEntryDoubles = 12;
inline constexpr int kCountLane = 3;
inline constexpr int kEdgeLane = 10;

// The AVX2 kernel's entry holds the same sums in one 64-byte cache line, as
// eight int64 words kept modulo 2^64 (the integral image wraps; a window sum,
// a difference of entries taken modulo 2^64 as well, is exact because it is
// far below 2^63):
//   [xx, xy, xz, yy] [yz, zz, x + 2^32 y, z + 2^32 c],  c = n + kSimdEdgeWeight * edges.
// Unpacking a window's pair word w = X + 2^32 Y: X is its low 32 bits read as
// int32, Y its high 32 bits plus 1 where X < 0 (the borrow); this needs
// |X|, |Y| < 2^31: |x|, |y|, |z| <= n q <= 1089 * 81921 < 2^27 (normals.cpp
// checks n q < 2^31 for the actual optics), and c <= n + kSimdEdgeWeight * n <
// 2^23. Z >= 0, so the z pair has no borrow. n <= (2k+1)^2 <= 1089 <
// kSimdEdgeWeight, so c's low 12 bits are the window's count of valid pixels,
// the rest its count of edge pixels. The S sums are below n q^2 < 2^51, so
// they convert to double exactly. Every sum is therefore the very integer of
// the 12-double entry and the outputs do not change.
inline constexpr int kSimdEntryWords = 8;
inline constexpr int kSimdEdgeShift = 12;
inline constexpr int kSimdEdgeWeight = 1 << kSimdEdgeShift;

// Quantisation rounds half to even by adding and subtracting 1.5 * 2^52
// (exact for |v| < 2^51 in the default rounding mode): both kernels use it,
// and the AVX2 kernel also reads the rounded integer from the sum's low
// mantissa bits (its bits minus those of kRoundingShift).
inline constexpr double kRoundingShift = 6755399441055744.0;  // 1.5 * 2^52

// A window whose scatter is (nearly) one-dimensional has no defined normal.
// With C's eigenvalues l1 <= l2 <= l3, the test is
//   m2 >= kMinSpreadRatio * tr^2,  m2 = l1 l2 + l1 l3 + l2 l3,  tr = l1+l2+l3,
// i.e. roughly l2 / l3 >= 1e-3: a strip 3% as wide as it is long. A floor seen
// at 5 m from 0.5 m height has l2 / l3 ~ 1e-2 and still passes.
inline constexpr double kMinSpreadRatio = 1e-3;

// Padding (in floats) on each side of the padded depth rows the AVX2 kernel
// reads its +-1 neighbours from.
inline constexpr int kRowPadFloats = 8;

// Mirrors kMaxSupportedHalfWindowPx (normals.hpp pulls in Eigen, which this
// header must not); normals.cpp static_asserts that the two agree.
inline constexpr int kMaxHalfWindowPx = 16;
static_assert((2 * kMaxHalfWindowPx + 1) * (2 * kMaxHalfWindowPx + 1) < kSimdEdgeWeight,
              "a window's count of valid pixels must fit below the edge weight");

// Entries of padding on each side of an integral row (see KernelView::ring).
inline constexpr int kRingPadEntries = kMaxHalfWindowPx;

// Everything a kernel needs; owned by NormalEstimator::Impl, sized once.
struct KernelView {
  int width_px = 0;
  int height_px = 0;
  int min_half_window_px = 0;
  int max_half_window_px = 0;
  // half window = round(clamp(half_window_numerator / z, min, max)) with
  // round(q) = int(q + 0.5); half_window_numerator = 0.5 * window_m * fx.
  double half_window_numerator = 0.0;
  double min_valid_fraction = 0.0;
  // A pixel holds depth iff min_depth_f <= z <= max_depth_f (float compare; the
  // bounds are the floats equivalent to the double config bounds, NaN fails).
  float min_depth_f = 0.0f;
  float max_depth_f = 0.0f;
  // Two valid 4-neighbours a, b jump iff |a - b| > jump_per_m2 * (m * m),
  // m = min(a, b), all in float. A pixel is an edge pixel iff it jumps to any
  // of its 4 neighbours (so both sides of a jump are flagged, symmetrically).
  float jump_per_m2 = 0.0f;
  // 1: every pixel's window is evaluated. 2: only even rows' windows are; a
  // pixel (u, v) of an odd row takes the normal of (u, v - 1) when it holds
  // depth itself and that normal is valid (else NaN), turned so n . p <= 0
  // for its own point p (the same sign test as an evaluated normal's).
  int evaluate_every_nth_row = 1;
  // Likewise for columns, within the evaluated rows: 2 evaluates only even
  // columns' windows; a pixel of an odd column takes the valid normal of the
  // pixel left of it (both holding depth), turned for its own point. A pixel
  // of a skipped row takes the one above whatever its column.
  int evaluate_every_nth_column = 1;

  // Per column / row ray factors, padded with zeros to width_px + 8 entries:
  // x = col_x[u] * z (double), x_q = round_half_even(col_xq[u] * z) with
  // col_xq = col_x / kPointQuantumM (an exact power-of-two scaling), likewise y.
  // col_xf / row_yf are float copies used only to orient normals.
  const double* col_x = nullptr;
  const double* col_xq = nullptr;
  const float* col_xf = nullptr;
  const double* row_y = nullptr;
  const double* row_yq = nullptr;
  const float* row_yf = nullptr;

  // Rolling band of integral-image rows: integral row i (sums over image rows
  // < i and, at entry j, columns < j) lives in ring slot i % ring_rows, which
  // begins at ring + (i % ring_rows) * ring_row_entries * kEntryDoubles (the
  // scalar kernel) or * kSimdEntryWords (the AVX2 kernel's entries).
  // Entry 0 is always zero; ring_rows = 2 * max_half_window_px + 2, enough for
  // rows v-k .. v+k+1. Each slot also has kRingPadEntries entries before entry
  // 0 (always zero) and at least kRingPadEntries after entry width_px; the
  // AVX2 kernel fills the latter with copies of entry width_px, so a window's
  // corner column u-k or u+k+1 may be read unclipped and gives what the
  // column clipped to [0, width_px] would (the scalar kernel clips instead).
  double* ring = nullptr;
  int ring_rows = 0;
  std::ptrdiff_t ring_row_entries = 0;

  // AVX2 scratch (null for the scalar kernel), rows of padded_row_floats
  // floats with kRowPadFloats in front: two padded depth rows (pads NaN) and
  // three jump rows (right-neighbour jumps, and down-neighbour jumps of this
  // and the previous row; pads zero); an edge-flag row of width_px + 16.
  float* padded_rows = nullptr;
  float* jump_rows = nullptr;
  std::ptrdiff_t padded_row_floats = 0;
  float* edge_row = nullptr;
};

// Output buffers: width*height*3 floats each (Eigen::Vector3f is 3 packed floats).
struct KernelFrame {
  const float* depth_m = nullptr;
  float* points_m = nullptr;
  float* normals = nullptr;
};

// The scalar reference, defined in normals_scalar.cpp; any CPU, any width.
void compute_normals_scalar(const KernelView& view, const KernelFrame& frame);
// Defined in normals_avx2.cpp; call only when the CPU has AVX2 and FMA and
// width_px >= 8.
void compute_normals_avx2(const KernelView& view, const KernelFrame& frame);
// The same source built for AVX-512 F/VL/DQ/BW (normals_avx512vl.cpp): the
// same 256-bit operations in the same order, so bit-identical output, but 32
// vector registers. Call only when cpu_has_avx512vl() and width_px >= 8.
void compute_normals_avx512vl(const KernelView& view, const KernelFrame& frame);

}  // namespace travd::normals_detail
