// Camera-to-map transform from gravity, the base's odometry pose and the
// camera's mount on the base.
//
// Purpose: wheel odometry knows where the base is and where it heads, but not
// how the camera is tilted (mount tolerances, a pitching chassis); the IMU or
// the Kinect accelerometer knows the tilt but not the heading. This combines
// the two into the CameraToMap the engine needs.
//
// Contract (pure functions, no state):
// - Frames: camera optical (x right, y down, z forward); base (x forward,
//   y left, z up); odometry/map (z up). Gravity points down, any units.
// - R = Rz(base_yaw + camera_yaw) * R_gravity, where R_gravity takes the
//   camera into a level frame whose +x is the camera's horizontal forward
//   (travd::gravity_aligned_rotation). Only the base's heading (yaw of its
//   x axis) is used from its orientation.
// - t = base_position + Rz(base_yaw) * mount offset (camera centre in the
//   base frame).
// - Unusable gravity (zero, non-finite, camera looking straight up or down)
//   gives std::nullopt.
#pragma once

#include <optional>

#include "core/types.hpp"

namespace travd::pose {

// Where the camera sits on the base.
struct CameraMount {
  double camera_x_m = 0.0;  // camera centre in the base frame: forward,
  double camera_y_m = 0.0;  // left,
  double camera_z_m = 0.0;  // up
  // Heading of the camera's horizontal forward relative to base +x
  // (counter-clockwise seen from above, so +90 looks to the left).
  double camera_yaw_deg = 0.0;
};

// What attitude the mount allows the camera (core/geometry.hpp defines pitch
// and roll): a gravity estimate implying a camera pitched outside [min, max]
// below the horizon, or rolled by more than camera_roll_max_deg (upside down
// is +-180), comes from a wrong axis mapping, a sensor fault or a robot on
// its side, and is not used (daemon/gravity_choice.hpp).
struct MountLimits {
  double camera_pitch_down_min_deg = -30.0;
  double camera_pitch_down_max_deg = 70.0;
  double camera_roll_max_deg = 45.0;
};

// Heading of the rotated +x axis projected on the horizontal plane, radians
// in (-pi, pi]; 0 when that axis is vertical.
[[nodiscard]] double heading_rad(const Eigen::Quaterniond& orientation) noexcept;
[[nodiscard]] double heading_rad(const Eigen::Matrix3d& rotation) noexcept;

// Heading of a camera's horizontal forward (its optical z axis) given its
// camera-to-map rotation; 0 when the camera looks straight up or down.
[[nodiscard]] double camera_heading_rad(const Eigen::Matrix3d& camera_to_map_rotation) noexcept;

// Rotation about the map z axis.
[[nodiscard]] Eigen::Matrix3d yaw_rotation(double yaw_rad) noexcept;

// From the precomputed level rotation (R_gravity above).
[[nodiscard]] CameraToMap compose_camera_to_map(const Eigen::Matrix3d& level_from_camera,
                                                const Eigen::Vector3d& base_position_m, double base_yaw_rad,
                                                const CameraMount& mount) noexcept;

[[nodiscard]] std::optional<CameraToMap> compose_camera_to_map(const Eigen::Vector3d& gravity_cam,
                                                               const Eigen::Vector3d& base_position_m,
                                                               const Eigen::Quaterniond& base_orientation,
                                                               const CameraMount& mount) noexcept;

}  // namespace travd::pose
