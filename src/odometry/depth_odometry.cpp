#include "odometry/depth_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/angles.hpp"
#include "odometry/twist.hpp"

namespace travd {
namespace {

using odometry_detail::apply_left_twist;
using odometry_detail::left_twist_between;
using odometry_detail::orthonormalised;
using odometry_detail::rotation_angle_rad;
using odometry_detail::skew;


Eigen::Isometry3d guess_motion(const OdometryInput& input, const MotionModel& motion_model) {
  if (input.prior_motion) return *input.prior_motion;
  Eigen::Isometry3d motion = motion_model.predict();
  if (input.prior_rotation) motion.linear() = *input.prior_rotation;
  return motion;
}

}  // namespace

DepthOdometry::DepthOdometry(const OdometryConfig& config, const Intrinsics& intrinsics,
                             const CameraToMap& start_camera_to_map)
    : config_((validate(config), config)),
      limits_(AssociationLimits::from(config)),
      normals_(intrinsics, config.normal_window_m, config.normal_jump_m_at_1m, config.normal_max_half_window_px,
               config.normal_keep_stage_within_deg),
      model_(intrinsics, config.model_stride_px),
      motion_model_(config.velocity_window_frames) {
  samples_.reserve(intrinsics.width_px, intrinsics.height_px, config.finest_stride_px);
  reset(start_camera_to_map);
}

void DepthOdometry::reset(const CameraToMap& start_camera_to_map) {
  start_ = start_camera_to_map;
  initialised_ = false;
  model_.clear();
  motion_model_.clear();
  previous_weak_projector_.setZero();
}

void DepthOdometry::take_keyframe(const NormalImage& frame, const CameraToMap& camera_to_map) {
  model_.assign(frame, normals_);
  keyframe_to_map_ = camera_to_map;
}

void DepthOdometry::add_gravity_prior(const Eigen::Vector3d& gravity_cam,
                                      const Eigen::Isometry3d& keyframe_from_current, Matrix6d& information,
                                      Vector6d& gradient) const {
  if (!(config_.gravity_sigma_deg > 0.0) || !gravity_cam.allFinite() || !(gravity_cam.norm() > 0.0)) return;
  // "Down" as the map sees it, in the keyframe frame, against the measured
  // down carried into the keyframe frame by the estimate: r = g' - d, and
  // under the left twist g' -> g' + w x g', so dr/dw = -[g']x.
  const Eigen::Vector3d down_in_keyframe = keyframe_to_map_.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
  const Eigen::Vector3d g = keyframe_from_current.linear() * gravity_cam.normalized();
  const Eigen::Matrix3d jacobian = -skew(g);
  const double sigma_rad = radians_from_degrees(config_.gravity_sigma_deg);
  const double weight = 1.0 / (sigma_rad * sigma_rad);
  information.topLeftCorner<3, 3>() += weight * jacobian.transpose() * jacobian;
  gradient.head<3>() += weight * jacobian.transpose() * (g - down_in_keyframe);
}

int DepthOdometry::align(const NormalImage& frame, const OdometryInput& input,
                         Eigen::Isometry3d& keyframe_from_current) {
  const double inv_sigma_sq = 1.0 / (config_.point_sigma_m * config_.point_sigma_m);
  const double converged_rad = radians_from_degrees(config_.converged_rotation_deg);
  const WeakThresholds thresholds{config_.min_information_eigenvalue,
                                  config_.min_information_eigenvalue * config_.weak_rejoin_factor};
  int steps = 0;
  for (int level = config_.pyramid_levels - 1; level >= 0; --level) {
    gather_samples(frame, config_.finest_stride_px << level, normals_, samples_);
    for (int it = 0; it < config_.max_iterations_per_level; ++it) {
      accumulate_point_to_plane(samples_, model_, keyframe_from_current, limits_, sums_);
      if (sums_.inliers < 6) break;  // nothing to solve at this level; try finer
      Matrix6d information = sums_.jtwj * inv_sigma_sq;
      Vector6d gradient = sums_.jtwr * inv_sigma_sq;
      if (input.gravity_cam) add_gravity_prior(*input.gravity_cam, keyframe_from_current, information, gradient);
      rotation_scale_m_ = std::max(std::sqrt(sums_.range_sq_sum / sums_.inliers), 0.1);
      analysis_ = solve_constrained(information, gradient, sums_.weight_sum * inv_sigma_sq, rotation_scale_m_,
                                    thresholds, previous_weak_projector_);
      information_ = information;
      if (!analysis_.ok) return -1;
      apply_left_twist(analysis_.step, keyframe_from_current);
      ++steps;
      if (analysis_.step.tail<3>().norm() < config_.converged_translation_m &&
          analysis_.step.head<3>().norm() < converged_rad) {
        break;
      }
    }
  }
  return steps;
}

void DepthOdometry::keep_guess_in_weak_directions(const Eigen::Isometry3d& guess,
                                                  Eigen::Isometry3d& estimate) const {
  if (analysis_.held_projector.isZero()) return;
  // Each level and step finds its own weak subspace, and a direction that a
  // coarse level thought observed may have moved; so, finally, the whole
  // correction from the guess loses its component in the finest level's
  // weak subspace (scaled coordinates: rotations times L).
  Vector6d d;
  d << rotation_scale_m_, rotation_scale_m_, rotation_scale_m_, 1.0, 1.0, 1.0;
  Vector6d scaled = d.cwiseProduct(left_twist_between(guess, estimate));
  scaled -= analysis_.held_projector * scaled;
  estimate = guess;
  apply_left_twist(scaled.cwiseQuotient(d), estimate);
}

OdometryReason DepthOdometry::loss_reason(const OdometryResult& r, const Eigen::Isometry3d& motion,
                                          double timestamp_s) const {
  if (sums_.valid_samples < config_.min_inliers) return OdometryReason::kTooFewPoints;
  if (r.inliers < config_.min_inliers || r.inlier_share < config_.min_inlier_share) {
    return OdometryReason::kTooFewInliers;
  }
  if (r.rms_residual_m > config_.max_rms_residual_m) return OdometryReason::kResidualTooHigh;
  const double dt = std::max(timestamp_s - last_timestamp_s_, config_.min_frame_interval_s);
  if (motion.translation().norm() > config_.max_speed_mps * dt ||
      rotation_angle_rad(motion.linear()) > radians_from_degrees(config_.max_rotation_rate_deg_s) * dt) {
    return OdometryReason::kImplausibleJump;
  }
  return OdometryReason::kNone;
}

bool DepthOdometry::wants_keyframe(const Eigen::Isometry3d& keyframe_from_current, double inlier_share) const {
  return keyframe_from_current.translation().norm() > config_.keyframe_translation_m ||
         rotation_angle_rad(keyframe_from_current.linear()) > radians_from_degrees(config_.keyframe_rotation_deg) ||
         inlier_share < config_.keyframe_min_inlier_share;
}

OdometryResult DepthOdometry::track(const NormalImage& frame, const OdometryInput& input) {
  if (frame.width_px != model_.image_width() || frame.height_px != model_.image_height() ||
      frame.points_m.size() != frame.normals.size()) {
    throw std::invalid_argument("DepthOdometry::track: frame size differs from the intrinsics");
  }
  normals_.prepare(frame);
  OdometryResult result;
  if (!initialised_) {
    take_keyframe(frame, start_);
    last_timestamp_s_ = input.timestamp_s;
    motion_model_.push(start_);
    initialised_ = true;
    result.camera_to_map = start_;
    result.new_keyframe = true;
    return result;  // kInitialising, kFirstFrame
  }
  const Eigen::Isometry3d motion_guess = guess_motion(input, motion_model_);
  const CameraToMap predicted = orthonormalised(motion_model_.last() * motion_guess);
  Eigen::Isometry3d keyframe_from_current = keyframe_to_map_.inverse() * predicted;

  const Eigen::Isometry3d guess = keyframe_from_current;
  const int steps = align(frame, input, keyframe_from_current);
  if (steps > 0) keep_guess_in_weak_directions(guess, keyframe_from_current);
  result.iterations = std::max(steps, 0);
  result.inliers = sums_.inliers;
  result.inlier_share = sums_.valid_samples > 0 ? static_cast<double>(sums_.inliers) / sums_.valid_samples : 0.0;
  result.rms_residual_m = sums_.inliers > 0 ? std::sqrt(sums_.residual_sq_sum / sums_.inliers) : 0.0;
  result.information = information_;
  result.eigenvalues = analysis_.eigenvalues;
  result.eigenvectors = analysis_.eigenvectors;
  result.weak_count = analysis_.weak_count;
  result.weak_mask = analysis_.weak_mask;
  result.rotation_scale_m = rotation_scale_m_;

  const CameraToMap pose = orthonormalised(keyframe_to_map_ * keyframe_from_current);
  const Eigen::Isometry3d motion = orthonormalised(motion_model_.last().inverse() * pose);
  result.reason = steps < 0 ? OdometryReason::kSolverFailed : loss_reason(result, motion, input.timestamp_s);
  last_timestamp_s_ = input.timestamp_s;
  if (result.reason != OdometryReason::kNone) {
    result.status = OdometryStatus::kLost;
    result.camera_to_map = predicted;
    result.new_keyframe = true;
    take_keyframe(frame, predicted);
    // The velocity that led here is suspect: restart from rest (or the prior),
    // else one bad estimate would carry every later guess out of reach; and
    // the new model's directions owe nothing to the old one's.
    motion_model_.clear();
    motion_model_.push(predicted);
    previous_weak_projector_.setZero();
    return result;
  }
  const bool degenerate = analysis_.weak_count > 0;
  result.status = degenerate ? OdometryStatus::kDegenerate : OdometryStatus::kGood;
  result.reason = degenerate ? OdometryReason::kWeakDirections : OdometryReason::kNone;
  result.camera_to_map = pose;
  motion_model_.push(pose);
  previous_weak_projector_ = analysis_.weak_projector;
  if (wants_keyframe(keyframe_from_current, result.inlier_share)) {
    take_keyframe(frame, pose);
    result.new_keyframe = true;
  }
  return result;
}

}  // namespace travd
