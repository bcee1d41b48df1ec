// Small rigid-motion helpers of the odometry, in its twist convention
// (odometry_types.hpp: (rx ry rz tx ty tz), applied on the left).
//
// Contract: pure inline functions on fixed-size Eigen types; no allocation.
#pragma once

#include <algorithm>
#include <cmath>

#include "odometry/odometry_types.hpp"

namespace travd::odometry_detail {

inline double rotation_angle_rad(const Eigen::Matrix3d& r) {
  // Clamped so rounding just above 1 cannot give NaN.
  return std::acos(std::clamp((r.trace() - 1.0) * 0.5, -1.0, 1.0));
}

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// T <- exp(step) T for the left twist (rx ry rz tx ty tz): the rotation by
// the exact angle-axis, the translation added (first order, consistent with
// the Jacobian q -> q + w x q + t; Gauss-Newton iterates the rest away).
inline void apply_left_twist(const Vector6d& step, Eigen::Isometry3d& t) {
  const Eigen::Vector3d w = step.head<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d r =
      angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  t.linear() = r * t.linear();
  t.translation() = r * t.translation() + step.tail<3>();
}

// Products of rotations drift from orthonormality by rounding, and chaining
// pose = last * (last^-1 * pose) (Isometry's inverse is the transpose) doubles
// that drift every frame; projecting back onto SO(3) keeps it at rounding.
inline Eigen::Isometry3d orthonormalised(const Eigen::Isometry3d& t) {
  Eigen::Isometry3d out = t;
  out.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
  return out;
}

// The left twist taking from to to (the inverse of apply_left_twist).
inline Vector6d left_twist_between(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
  const Eigen::Matrix3d r = to.linear() * from.linear().transpose();
  const Eigen::AngleAxisd angle_axis(r);
  Vector6d twist;
  twist.head<3>() = angle_axis.angle() * angle_axis.axis();
  twist.tail<3>() = to.translation() - r * from.translation();
  return twist;
}

}  // namespace travd::odometry_detail
