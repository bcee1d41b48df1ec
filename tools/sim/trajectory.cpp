#include "sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/angles.hpp"

namespace travd::sim {
namespace {

double radians(double deg) { return travd::radians_from_degrees(deg); }

// Drives dt_s at speed v and turn rate omega from (xy, heading).
void advance(Eigen::Vector2d& xy, double& heading, double v, double omega, double dt_s) {
  const double heading0 = heading;
  heading = heading0 + omega * dt_s;
  if (std::abs(omega) < 1e-12) {
    xy += v * dt_s * Eigen::Vector2d(std::cos(heading0), std::sin(heading0));
  } else {
    // Integral of v * (cos h, sin h) with h = h0 + omega t.
    const double radius_m = v / omega;
    xy += radius_m * Eigen::Vector2d(std::sin(heading) - std::sin(heading0), std::cos(heading0) - std::cos(heading));
  }
}

}  // namespace

double frame_elapsed_s(const TrajectoryConfig& config, int frame) {
  return static_cast<double>(frame) / config.rate_hz;
}

Eigen::Matrix3d camera_rotation(double heading_rad, double pitch_down_rad) {
  const Eigen::Vector3d forward(std::cos(heading_rad), std::sin(heading_rad), 0.0);
  const Eigen::Vector3d left(-std::sin(heading_rad), std::cos(heading_rad), 0.0);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double c = std::cos(pitch_down_rad);
  const double s = std::sin(pitch_down_rad);
  Eigen::Matrix3d r;
  r.col(0) = -left;               // image x: right
  r.col(1) = -c * up - s * forward;  // image y: down, tilted back with the pitch
  r.col(2) = c * forward - s * up;   // optical axis, pitched down
  return r;
}

TrajectorySample trajectory_at(const TrajectoryConfig& config, double elapsed_s) {
  const double v = config.speed_mps;
  Eigen::Vector2d xy = config.start_xy_m;
  double heading = radians(config.start_heading_deg);
  double omega = radians(config.turn_rate_deg_s);
  double remaining_s = elapsed_s;
  // Each segment in closed form; the turn rate of the segment holding
  // elapsed_s is the one whose centripetal acceleration the sensor feels.
  for (const TurnSegment& segment : config.segments) {
    omega = radians(segment.turn_rate_deg_s);
    const double dt = std::min(remaining_s, segment.duration_s);
    advance(xy, heading, v, omega, dt);
    remaining_s -= dt;
    if (remaining_s <= 0.0) break;
  }
  if (remaining_s > 0.0) {
    omega = radians(config.turn_rate_deg_s);
    advance(xy, heading, v, omega, remaining_s);
  }

  TrajectorySample sample;
  sample.timestamp_s = config.start_time_s + elapsed_s;
  const Eigen::Matrix3d rotation = camera_rotation(heading, radians(config.camera_pitch_down_deg));
  sample.camera_to_world.linear() = rotation;
  sample.camera_to_world.translation() =
      Eigen::Vector3d(xy.x(), xy.y(), config.ground_z_m + config.camera_height_m);

  // Centripetal acceleration of the arc plus the reaction to gravity.
  const Eigen::Vector3d acceleration_world = v * omega * Eigen::Vector3d(-std::sin(heading), std::cos(heading), 0.0);
  const Eigen::Vector3d specific_force_world = acceleration_world + Eigen::Vector3d(0.0, 0.0, kGravityMps2);
  sample.specific_force_cam_mps2 = rotation.transpose() * specific_force_world;
  return sample;
}

}  // namespace travd::sim
