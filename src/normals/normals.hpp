// Surface normals from a depth image through integral images (paper III-B).
//
// Purpose: for every pixel, the normal of the local surface patch around it,
// computed in O(1) per pixel from integral images of P = sum(x,y,z,1) and
// S = sum(p p^T) over a square window whose pixel size follows the depth, so it
// covers a roughly constant metric patch (window_m).
//
// Numerics: point coordinates are quantised to a binary fixed point
// (kPointQuantumM) and the integral images hold exact integers (in double
// storage, all sums < 2^53). The window covariance N*S - P*P^T is therefore
// exact whatever the distance from the camera, so there is none of the
// cancellation that float E[xx]-E[x]^2 integral images suffer far from the
// origin; only the final 3x3 eigen problem runs in floating point.
//
// Contract: no I/O, no clock, no threads. The estimator allocates every buffer
// in its constructor for the intrinsics it is given; compute() then never
// allocates. Pixels without depth get a NaN point; pixels whose window holds
// too few valid points or straddles a depth discontinuity get a NaN normal.
// Normals are unit length and oriented towards the camera (n . p < 0).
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
};

// Hard limits that keep the fixed-point integral images exact (all sums < 2^53).
inline constexpr double kPointQuantumM = 1.0 / 8192.0;
inline constexpr double kMaxSupportedDepthM = 10.0;
inline constexpr int kMaxSupportedHalfWindowPx = 16;
inline constexpr int kMaxSupportedImagePixels = 640 * 480;

enum class NormalsPath : std::uint8_t {
  kScalar,  // reference: straightforward per pixel, Eigen's direct 3x3 solver
  kSimd,    // vectorised: AVX2 when the CPU has it, else falls back to kScalar
};

class NormalEstimator {
 public:
  // Throws std::invalid_argument when the config or intrinsics are outside the
  // supported limits above (the config loader checks these first).
  NormalEstimator(const NormalsConfig& config, const Intrinsics& intrinsics,
                  NormalsPath path = NormalsPath::kSimd);
  ~NormalEstimator();
  NormalEstimator(NormalEstimator&&) noexcept;
  NormalEstimator& operator=(NormalEstimator&&) noexcept;

  // depth must have the estimator's resolution; out is resized on first use
  // only (same resolution afterwards means no allocation).
  void compute(const DepthImage& depth, NormalImage& out);

  // The path actually used (kSimd degrades to kScalar without AVX2).
  [[nodiscard]] NormalsPath path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace travd
