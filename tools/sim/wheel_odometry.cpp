#include "sim/wheel_odometry.hpp"

#include <cmath>
#include <numbers>

#include "core/angles.hpp"

namespace travd::sim {
namespace {


double wrapped(double angle_rad) { return std::remainder(angle_rad, 2.0 * std::numbers::pi); }

Eigen::Matrix2d planar_rotation(double angle_rad) {
  Eigen::Matrix2d r;
  r << std::cos(angle_rad), -std::sin(angle_rad), std::sin(angle_rad), std::cos(angle_rad);
  return r;
}

}  // namespace

double camera_heading_rad(const CameraToMap& camera_to_world) {
  const Eigen::Vector3d forward = camera_to_world.linear().col(2);
  return std::atan2(forward.y(), forward.x());
}

WheelOdometry::WheelOdometry(const WheelOdometryConfig& config, SimRandom rng) : config_(config), rng_(rng) {}

CameraToMap WheelOdometry::update(const CameraToMap& true_pose) {
  const double true_heading = camera_heading_rad(true_pose);
  if (!started_) {
    started_ = true;
    heading_rad_ = true_heading;
    position_xy_m_ = true_pose.translation().head<2>();
  } else {
    const double previous_heading = camera_heading_rad(previous_true_);
    const Eigen::Vector2d step = true_pose.translation().head<2>() - previous_true_.translation().head<2>();
    const double s = step.norm();
    // The step as the robot saw it (in its own heading), replayed from the
    // odometry's heading with its scale and noise.
    const Eigen::Vector2d local = planar_rotation(-previous_heading) * step;
    const double length_factor = (1.0 + config_.scale_error) * (1.0 + config_.distance_noise_fraction * rng_.gaussian());
    position_xy_m_ += planar_rotation(heading_rad_) * local * length_factor;
    heading_rad_ += wrapped(true_heading - previous_heading) +
                    travd::radians_from_degrees(config_.heading_drift_deg_per_m * s +
                     config_.heading_noise_deg_per_sqrt_m * std::sqrt(s) * rng_.gaussian());
  }
  previous_true_ = true_pose;
  CameraToMap out = true_pose;
  out.linear() = Eigen::AngleAxisd(wrapped(heading_rad_ - true_heading), Eigen::Vector3d::UnitZ()) * true_pose.linear();
  out.translation().head<2>() = position_xy_m_;
  return out;
}

}  // namespace travd::sim
