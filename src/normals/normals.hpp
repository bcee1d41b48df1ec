// Surface normals from a depth image through integral images (paper III-B).
//
// Purpose: for every pixel, the normal of the local surface patch around it,
// computed in O(1) per pixel from integral images of P = sum(x,y,z,1) and
// S = sum(p p^T) over a square window whose pixel size follows the depth, so it
// covers a roughly constant metric patch (window_m).
//
// Numerics: point coordinates are quantised to a binary fixed point
// (kPointQuantumM) and the integral images hold exact integers (the scalar
// kernel in double storage, all sums < 2^53; the AVX2 kernel as int64 words
// modulo 2^64, whose window sums are exact and the same integers:
// normals_kernel.hpp, kSimdEntryWords). The window covariance N*S - P*P^T is
// therefore exact whatever the distance from the camera, so there is none of
// the cancellation that float E[xx]-E[x]^2 integral images suffer far from the
// origin; only the final 3x3 eigen problem runs in floating point.
//
// Contract: no I/O, no clock, no threads, no globals (one estimator per
// thread). The estimator allocates every buffer in its constructor for the
// intrinsics it is given; compute() then never allocates. Integral rows are
// kept in a rolling band of 2 * max_half_window_px + 2 rows rather than a full
// 25 MB image, so they stay in cache: 1.7 MB at 640 px, k = 12 for the scalar
// kernel, 1.1 MB for the AVX2 kernel, whose entries are one 64-byte line.
//
// Per pixel (u, v) with depth z:
//   point   p = ((u - cx) / fx * z, (v - cy) / fy * z, z); NaN when z is 0,
//           non-finite or outside [min_depth_m, max_depth_m].
//   window  half size k = int(clamp(0.5 * window_m * fx / z, min, max) + 0.5),
//           [u-k, u+k] x [v-k, v+k] clipped to the image.
//   normal  eigenvector of the smallest eigenvalue of the window's covariance,
//           unit length, n . p < 0; NaN when p is NaN or the window
//             - has fewer valid pixels than min_valid_fraction * (clipped area),
//             - contains an edge pixel: one whose depth jumps to any of its
//               4 neighbours by more than discontinuity_jump_m_at_1m * z^2
//               (z the nearer of the two, both valid); both pixels of a jump
//               are edge pixels, so the rule is symmetric,
//             - is line-like: l2 / l3 below ~1e-3, with l1 <= l2 <= l3 the
//               covariance eigenvalues (the points are nearly collinear).
// With evaluate_every_nth_row / _column = 2 (the default) only the pixels of
// even rows and columns are evaluated so; the others copy a neighbour's normal
// (NormalsConfig says by which rule).
// Both paths decide validity from the same exact sums with the same
// operations, so their NaN masks and points are identical; their normals
// differ by rounding (well under 0.01 deg where l1 / l2 < 0.3).
#pragma once

#include <cstdint>
#include <memory>

#include "core/types.hpp"

namespace travd {

struct NormalsConfig {
  // Edge length of the metric patch each window covers (paper: "a roughly
  // constant metric patch"); the half window in pixels is
  // round(0.5 * window_m * f / z), clamped to [min, max]_half_window_px.
  double window_m = 0.06;
  int min_half_window_px = 1;
  int max_half_window_px = 12;
  // Fraction of the window's pixels that must hold depth for a normal.
  double min_valid_fraction = 0.6;
  // Neighbouring pixels whose depths differ by more than this times z^2 (z in
  // metres, so the threshold follows the Kinect's quadratic noise) mark a
  // discontinuity; a window containing one gives no normal.
  double discontinuity_jump_m_at_1m = 0.03;
  // Depths outside [min_depth_m, max_depth_m] are treated as invalid.
  double min_depth_m = 0.4;
  double max_depth_m = 5.0;
  // 1: every pixel's window is evaluated. 2: only even rows' windows (their
  // sums, covariance and eigen step were 73 % of the stage's time on a real
  // frame, the integral rows 27 %); a pixel of an odd row takes the normal of
  // the pixel above when it holds depth itself and that normal is valid, else
  // none, turned so that n . p < 0 for its own point. Evaluated pixels are bit
  // for bit the full evaluation; the odometry reads only even rows and columns
  // (its strides are even), so its input is unchanged; the grid's cells
  // average the copies.
  int evaluate_every_nth_row = 2;
  // Likewise for the columns of the evaluated rows (2 with 2: a 2x2 lattice,
  // 1/4 of the windows): an odd column's pixel takes the normal of the pixel
  // left of it by the same rule; a skipped row's pixel always the one above.
  // Measured 2026-12-18, this machine, real fr1_xyz frames: the lattice cut
  // the stage from 3.32 to 1.85 ms (every 2nd row alone: 2.26 ms), 28.6 M to
  // 18.2 M instructions a frame; the simulated 640x480 maps and the fr1_xyz
  // trajectory came out identical (docs/performance.md, the lattice).
  int evaluate_every_nth_column = 2;
};

// Hard limits that keep the fixed-point integral images exact (all sums < 2^53).
// With q the largest |coordinate| in quanta (81921 at 10 m) and n = (2k+1)^2
// pixels per window, the window terms N*S and P*P^T reach n^2 q^2 = 7.96e15
// at k = 16, below 2^53 = 9.007e15; an image channel sums at most
// 640*480*q^2 = 2.06e15; a window's P channel at most n q = 8.9e7 < 2^31 (the
// AVX2 kernel packs two in an int64). The constructor re-checks both bounds for the actual
// field of view, so optics with |x| or |y| > z at max_depth_m may be refused.
inline constexpr double kPointQuantumM = 1.0 / 8192.0;
inline constexpr double kMaxSupportedDepthM = 10.0;
inline constexpr int kMaxSupportedHalfWindowPx = 16;
inline constexpr int kMaxSupportedImagePixels = 640 * 480;

enum class NormalsPath : std::uint8_t {
  kScalar,  // reference: straightforward per pixel, Eigen's direct 3x3 solver
  kSimd,    // vectorised: AVX2+FMA when the CPU has them and the image is at
            // least 8 pixels wide, else falls back to kScalar. On a CPU with
            // AVX-512 F/VL/DQ/BW the same kernel source runs as built for it
            // (32 vector registers instead of 16, so no spills; still 256-bit
            // operations, bit-identical output)
  kAvx2,    // the AVX2 build of that kernel even where AVX-512 is present (for
            // tests and before / after benchmarks); else as kSimd
};

// The constructor's check of config against a camera: throws
// std::invalid_argument as NormalEstimator would. The config loader runs it
// for the Kinect source (whose intrinsics are config keys), so `travd
// check-config` refuses what the daemon's normals stage would.
void check_normals_config(const NormalsConfig& config, const Intrinsics& intrinsics);

class NormalEstimator {
 public:
  // Throws std::invalid_argument when the config or intrinsics are outside the
  // supported limits above (the config loader checks these first): needs
  // window_m > 0, 1 <= min_half_window_px <= max_half_window_px <= 16,
  // 0 < min_valid_fraction <= 1, discontinuity_jump_m_at_1m > 0,
  // evaluate_every_nth_row and _column 1 or 2,
  // 0 < min_depth_m < max_depth_m <= 10, 1..640*480 pixels, fx, fy > 0.
  NormalEstimator(const NormalsConfig& config, const Intrinsics& intrinsics,
                  NormalsPath path = NormalsPath::kSimd);
  ~NormalEstimator();
  NormalEstimator(NormalEstimator&&) noexcept;
  NormalEstimator& operator=(NormalEstimator&&) noexcept;

  // depth must have the estimator's resolution (else std::invalid_argument:
  // a wiring error, not bad sensor data); out is resized on first use only
  // (same resolution afterwards means no allocation). Every pixel of out is
  // rewritten on every call.
  void compute(const DepthImage& depth, NormalImage& out);

  // The path actually used: the one asked for, except that kSimd and kAvx2
  // degrade to kScalar without AVX2 (kSimd is reported whichever of the
  // kernel's two builds runs).
  // A moved-from estimator may only be destroyed or assigned to.
  [[nodiscard]] NormalsPath path() const;
  // The kernel build that runs, for reports: "AVX-512VL", "AVX2" or "scalar".
  [[nodiscard]] const char* kernel_name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace travd
