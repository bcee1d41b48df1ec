#include "pose/camera_pose.hpp"

#include <cmath>

#include "core/angles.hpp"
#include "core/geometry.hpp"

namespace travd::pose {

double heading_rad(const Eigen::Matrix3d& rotation) noexcept {
  const double x = rotation(0, 0);
  const double y = rotation(1, 0);
  if (std::hypot(x, y) < 1e-12) return 0.0;
  return std::atan2(y, x);
}

double camera_heading_rad(const Eigen::Matrix3d& camera_to_map_rotation) noexcept {
  const double x = camera_to_map_rotation(0, 2);
  const double y = camera_to_map_rotation(1, 2);
  if (std::hypot(x, y) < 1e-12) return 0.0;
  return std::atan2(y, x);
}

double heading_rad(const Eigen::Quaterniond& orientation) noexcept {
  return heading_rad(orientation.normalized().toRotationMatrix());
}

Eigen::Matrix3d yaw_rotation(double yaw_rad) noexcept {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

CameraToMap compose_camera_to_map(const Eigen::Matrix3d& level_from_camera, const Eigen::Vector3d& base_position_m,
                                  double base_yaw_rad, const CameraMount& mount) noexcept {
  const double camera_yaw_rad = radians_from_degrees(mount.camera_yaw_deg);
  CameraToMap camera_to_map = CameraToMap::Identity();
  camera_to_map.linear() = yaw_rotation(base_yaw_rad + camera_yaw_rad) * level_from_camera;
  camera_to_map.translation() =
      base_position_m + yaw_rotation(base_yaw_rad) * Eigen::Vector3d(mount.camera_x_m, mount.camera_y_m, mount.camera_z_m);
  return camera_to_map;
}

std::optional<CameraToMap> compose_camera_to_map(const Eigen::Vector3d& gravity_cam,
                                                 const Eigen::Vector3d& base_position_m,
                                                 const Eigen::Quaterniond& base_orientation,
                                                 const CameraMount& mount) noexcept {
  const auto level_from_camera = gravity_aligned_rotation(gravity_cam);
  if (!level_from_camera) return std::nullopt;
  return compose_camera_to_map(*level_from_camera, base_position_m, heading_rad(base_orientation), mount);
}

}  // namespace travd::pose
