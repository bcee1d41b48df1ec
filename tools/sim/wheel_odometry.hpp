// A wheel-odometry-like camera trajectory for the simulator: what a robot's
// base odometry, carried through the camera mount, would report. Written as
// odometry.txt beside groundtruth.txt so the odometry's prior path can be
// tested against the truth.
//
// Model, per frame, from the true camera poses (world z up): the horizontal
// step s = |dp_xy| and heading change dpsi of the camera's optical axis
// projected on the floor. The odometry integrates
//   psi_o += dpsi + heading_drift_deg_per_m * s + N(0, heading_noise_deg_per_sqrt_m^2 * s)
//   p_o   += (1 + scale_error) (1 + N(0, distance_noise_fraction^2)) Rz(psi_o_prev) Rz(-psi_prev) dp_xy
// starting at the true first pose. Height, roll and pitch are the truth's
// (base odometry does not measure them; the daemon takes them from gravity
// and the mount), so only the heading and the floor position drift.
//
// Contract: deterministic for (config, rng); no I/O, state of its own only.
#pragma once

#include <cstdint>

#include "core/types.hpp"
#include "sim/random.hpp"

namespace travd::sim {

struct WheelOdometryConfig {
  bool enabled = true;
  double heading_drift_deg_per_m = 1.0;      // systematic, > 0 drifts left
  double scale_error = 0.02;                 // distances reported 2 % long
  double distance_noise_fraction = 0.01;     // sigma of each step's length, relative
  double heading_noise_deg_per_sqrt_m = 0.1; // random walk of the heading
};

class WheelOdometry {
 public:
  WheelOdometry(const WheelOdometryConfig& config, SimRandom rng);

  // The odometry's camera pose for the next frame, given its true pose.
  CameraToMap update(const CameraToMap& true_camera_to_world);

 private:
  WheelOdometryConfig config_;
  SimRandom rng_;
  bool started_ = false;
  CameraToMap previous_true_ = CameraToMap::Identity();
  double heading_rad_ = 0.0;  // odometry heading
  Eigen::Vector2d position_xy_m_ = Eigen::Vector2d::Zero();
};

// Heading (rad, from world +x towards +y) of a camera's optical axis on the floor.
double camera_heading_rad(const CameraToMap& camera_to_world);

}  // namespace travd::sim
