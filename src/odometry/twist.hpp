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

// The exponential map of SE(3) and its inverse, for a twist (w, rho): the
// motion of a constant body velocity for unit time. Unlike the first-order
// left twist above, exp(k * log(T)) is exactly T^k, which is what scaling a
// velocity needs.
inline Eigen::Matrix3d se3_v_matrix(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d wx = skew(w);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * wx + wx * wx / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * wx + (theta - std::sin(theta)) / (t2 * theta) * wx * wx;
}
inline Eigen::Isometry3d se3_exp(const Vector6d& twist) {
  const Eigen::Vector3d w = twist.head<3>();
  const double angle = w.norm();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (angle > 0.0) t.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  t.translation() = se3_v_matrix(w) * twist.tail<3>();
  return t;
}
inline Vector6d se3_log(const Eigen::Isometry3d& t) {
  const Eigen::AngleAxisd angle_axis(t.linear());
  Vector6d twist;
  twist.head<3>() = angle_axis.angle() * angle_axis.axis();
  twist.tail<3>() = se3_v_matrix(twist.head<3>()).inverse() * t.translation();
  return twist;
}

}  // namespace travd::odometry_detail
