#include "core/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/angles.hpp"

namespace travd {

Intrinsics Intrinsics::kinect_default(int width_px, int height_px) {
  Intrinsics k;
  const double s = static_cast<double>(width_px) / 640.0;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = 525.0 * s;
  k.fy_px = 525.0 * s;
  // The optical centre scales with pixel centres, not edges: (c + 0.5) * s - 0.5.
  k.cx_px = (319.5 + 0.5) * s - 0.5;
  k.cy_px = (239.5 + 0.5) * static_cast<double>(height_px) / 480.0 - 0.5;
  return k;
}

std::optional<Eigen::Matrix3d> gravity_aligned_rotation(const Eigen::Vector3d& gravity_cam) {
  const double norm = gravity_cam.norm();
  if (!std::isfinite(norm) || norm < 1e-9) return std::nullopt;
  const Eigen::Vector3d up = -gravity_cam / norm;
  // Forward is the optical axis with its vertical part removed.
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ() - up * up.z();
  if (forward.norm() < 1e-6) return std::nullopt;
  forward.normalize();
  const Eigen::Vector3d left = up.cross(forward);
  Eigen::Matrix3d map_from_cam;
  map_from_cam.row(0) = forward.transpose();
  map_from_cam.row(1) = left.transpose();
  map_from_cam.row(2) = up.transpose();
  return map_from_cam;
}

double gravity_disagreement_deg(const CameraToMap& camera_to_map, const Eigen::Vector3d& gravity_cam) {
  const double norm = gravity_cam.norm();
  if (!std::isfinite(norm) || norm < 1e-9) return std::numeric_limits<double>::quiet_NaN();
  // Map gravity is -z; in the camera frame that is R^T * (0,0,-1).
  const Eigen::Vector3d implied = camera_to_map.rotation().transpose() * Eigen::Vector3d(0, 0, -1);
  const double c = std::clamp(implied.dot(gravity_cam / norm), -1.0, 1.0);
  return degrees_from_radians(std::acos(c));
}

CameraTilt camera_tilt_from_gravity(const Eigen::Vector3d& gravity_cam) {
  const double norm = gravity_cam.norm();
  CameraTilt tilt;
  if (!std::isfinite(norm) || norm < 1e-9) {
    tilt.pitch_down_deg = tilt.roll_deg = std::numeric_limits<double>::quiet_NaN();
    return tilt;
  }
  const Eigen::Vector3d g = gravity_cam / norm;
  tilt.pitch_down_deg = degrees_from_radians(std::asin(std::clamp(g.z(), -1.0, 1.0)));
  tilt.roll_deg = degrees_from_radians(std::atan2(g.x(), g.y()));
  return tilt;
}

double camera_heading_rad(const Eigen::Matrix3d& camera_to_map_rotation) {
  const Eigen::Vector3d forward = camera_to_map_rotation.col(2);
  return std::atan2(forward.y(), forward.x());
}

}  // namespace travd
