// One Gauss-Newton linearisation of point-to-plane ICP against a keyframe.
//
// For every stride-th pixel (u, v) of the current frame with a point p and a
// normal n_c: q = T p (T = keyframe_from_current), paired with the keyframe
// point m and normal n at q's projection; the pair is kept when
// |q - m| <= max_correspondence_m and (R n_c) . n >= cos(max_normal_angle).
// Residual r = n . (q - m); under a left twist (w, t) of T, q -> q + w x q + t,
// so the Jacobian row is J = [(q x n)^T, n^T]. The robust weight w(r) follows
// RobustLoss; H = sum w J J^T, b = sum w J r (not yet divided by sigma^2).
//
// Numerics: the per-pixel transform, tests and rank-one updates run in float
// (the points are float and millimetre-accurate); each image row's partial
// sums are flushed into double, since tens of thousands of updates summed in
// float would lose digits.
//
// Contract: pure; no allocation; the result is overwritten.
#pragma once

#include "odometry/keyframe_model.hpp"
#include "odometry/odometry_config.hpp"
#include "odometry/odometry_types.hpp"

namespace travd {

struct PointToPlaneSums {
  Matrix6d jtwj = Matrix6d::Zero();
  Vector6d jtwr = Vector6d::Zero();
  double weight_sum = 0.0;
  double residual_sq_sum = 0.0;  // unweighted r^2 over the inliers
  double range_sq_sum = 0.0;     // |q|^2 over the inliers (for the rotation scale)
  int inliers = 0;
  int valid_samples = 0;  // sampled pixels with a point and a normal
};

struct AssociationLimits {
  float max_distance_sq_m2 = 0.0025f;
  float min_normal_cos = 0.866f;
  RobustLoss loss = RobustLoss::kHuber;
  float robust_scale_m = 0.01f;

  static AssociationLimits from(const OdometryConfig& config);
};

void accumulate_point_to_plane(const NormalImage& current, const KeyframeModel& model,
                               const Eigen::Isometry3d& keyframe_from_current, int stride_px,
                               const AssociationLimits& limits, PointToPlaneSums& out);

}  // namespace travd
