// Kinect v1 depth model: the 11-bit raw disparity <-> metres conversion and the
// sensor's error model used by the simulator.
//
// Raw disparity to depth (metres), the widely used fit for the Kinect v1:
//   z = 1 / (raw * kKinectRawScale + kKinectRawOffset),   raw in [0, 2047)
// (2047 is the driver's "no reading" value). The conversions are header-only
// and depend on nothing else, so the daemon's Kinect acquisition can build its
// 2048-entry lookup table from the same functions (they live in namespace
// travd so that moving this part to src/acquire does not change call sites).
//
// Sensor error model (travd::sim::KinectModel), applied per pixel to the
// noise-free optical depth z (along the optical axis, not along the ray):
//   1. dropout at grazing incidence: probability 0 below dropout_start_deg,
//      rising as the square of (angle - start) / (90 deg - start) to 1 at
//      90 deg between ray and surface normal (quadratic rather than linear so
//      the floor 2-4 m ahead, seen at 75-82 deg from a 0.55 m camera, keeps
//      most of its pixels as it does on a real Kinect);
//   2. additive Gaussian noise, sigma = noise_coefficient_per_m * z^2;
//   3. quantisation: the nearest raw disparity of the noisy z, back to metres;
//   4. range gate: a result outside [min_range_m, max_range_m] is invalid (0).
// Deterministic for a given SimRandom; no allocation, no state of its own.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "sim/random.hpp"

namespace travd {

inline constexpr double kKinectRawScale = -0.0030711016;
inline constexpr double kKinectRawOffset = 3.3309495161;
inline constexpr int kKinectRawCount = 2047;  // valid raw values are 0 .. 2046

// Depth in metres of a raw disparity; 0 when raw is outside [0, 2047) or has no
// finite positive depth (raw >= 1085 lies beyond the fit's pole).
inline double kinect_raw_to_metres(int raw) {
  if (raw < 0 || raw >= kKinectRawCount) return 0.0;
  const double inverse_depth = static_cast<double>(raw) * kKinectRawScale + kKinectRawOffset;
  return inverse_depth > 0.0 ? 1.0 / inverse_depth : 0.0;
}

// Nearest raw disparity for a depth in metres; -1 when no raw value in
// [0, 2047) represents it (non-positive, non-finite, or closer than raw 0).
inline int kinect_metres_to_raw(double depth_m) {
  if (!(depth_m > 0.0) || !std::isfinite(depth_m)) return -1;
  const double raw = std::nearbyint((1.0 / depth_m - kKinectRawOffset) / kKinectRawScale);
  if (raw < 0.0 || raw >= static_cast<double>(kKinectRawCount)) return -1;
  return static_cast<int>(raw);
}

// The 2048-entry raw -> metres table (entry 2047 and unrepresentable raws are 0),
// with entries outside [min_range_m, max_range_m] also set to 0.
inline std::array<float, 2048> kinect_depth_table(double min_range_m, double max_range_m) {
  std::array<float, 2048> table{};
  for (int raw = 0; raw < 2048; ++raw) {
    const double z = kinect_raw_to_metres(raw);
    table[static_cast<std::size_t>(raw)] =
        (z >= min_range_m && z <= max_range_m) ? static_cast<float>(z) : 0.0f;
  }
  return table;
}

}  // namespace travd

namespace travd::sim {

struct KinectConfig {
  double noise_coefficient_per_m = 1.425e-3;  // sigma_z = coefficient * z^2
  double min_range_m = 0.5;
  double max_range_m = 4.5;
  double dropout_start_deg = 75.0;
  bool add_noise = true;
  bool quantise = true;
  bool dropouts = true;
};

class KinectModel {
 public:
  explicit KinectModel(const KinectConfig& config = {}) : config_(config) {}

  [[nodiscard]] double depth_sigma_m(double depth_m) const {
    return config_.noise_coefficient_per_m * depth_m * depth_m;
  }

  // incidence_deg: angle between the viewing ray and the surface normal (0 = head-on).
  [[nodiscard]] double dropout_probability(double incidence_deg) const {
    if (incidence_deg <= config_.dropout_start_deg) return 0.0;
    if (incidence_deg >= 90.0) return 1.0;
    const double t = (incidence_deg - config_.dropout_start_deg) / (90.0 - config_.dropout_start_deg);
    return t * t;
  }

  // Noise only (step 2), for tests and for callers that quantise elsewhere.
  [[nodiscard]] double noisy_depth_m(double depth_m, SimRandom& rng) const {
    return depth_m + depth_sigma_m(depth_m) * rng.gaussian();
  }

  // Steps 3 and 4: quantised and range-gated depth, 0 when invalid.
  [[nodiscard]] double quantised_depth_m(double depth_m) const {
    const double z = config_.quantise ? kinect_raw_to_metres(kinect_metres_to_raw(depth_m)) : depth_m;
    return (z >= config_.min_range_m && z <= config_.max_range_m) ? z : 0.0;
  }

  // The whole model for one pixel. Always draws two numbers from rng so a
  // pixel's noise does not depend on whether its neighbours dropped out.
  [[nodiscard]] double measure_m(double true_depth_m, double incidence_deg, SimRandom& rng) const {
    const double u = rng.uniform01();
    const double noise_m = depth_sigma_m(true_depth_m) * rng.gaussian();
    const double noisy = config_.add_noise ? true_depth_m + noise_m : true_depth_m;
    if (config_.dropouts && u < dropout_probability(incidence_deg)) return 0.0;
    return quantised_depth_m(noisy);
  }

  [[nodiscard]] const KinectConfig& config() const { return config_; }

 private:
  KinectConfig config_;
};

}  // namespace travd::sim
