// Kinect v1 depth model: the 11-bit raw disparity <-> metres conversion and the
// sensor's error model used by the simulator.
//
// Raw disparity <-> depth uses the live Kinect source's own conversion
// (src/kinect/kinect_depth.hpp), so simulated and live frames quantise alike.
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

#include "kinect/kinect_depth.hpp"
#include "sim/random.hpp"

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
    const double z = config_.quantise ? kinect::raw_to_metres(kinect::metres_to_raw(depth_m)) : depth_m;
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
