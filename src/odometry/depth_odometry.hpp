// Depth odometry: the paper's "incremental ICP-based matching approach that
// uses the point clouds and normal vectors" as a pose source (issue 8).
//
// Per frame (the NormalImage the normals stage already computed; its normals,
// or with normal_window_m > 0 the odometry's own from its points,
// local_normals.hpp):
//   1. Initial guess: last pose * motion, motion = input.prior_motion, else
//      (prior_rotation, constant-velocity translation), else constant velocity
//      (per frame, the mean over velocity_window_frames, motion_model.hpp).
//   2. Point-to-plane ICP against the keyframe model (point_to_plane.hpp),
//      coarse to fine over pyramid_levels pixel strides, Gauss-Newton on the
//      left twist with robust weights; each step solved only in the directions
//      the data observe (degeneracy.hpp), so weak directions keep the guess;
//      a direction weak in the previous frame must clear a higher threshold to
//      count as observed again (weak_rejoin_factor).
//   3. Gravity prior (input.gravity_cam): the camera's "down" mapped into the
//      gravity-aligned map frame should be -z; a residual on that direction
//      with sigma gravity_sigma_deg joins the normal equations.
//   4. Verdict: lost when the finest level has fewer than min_inliers pairs or
//      an inlier share below min_inlier_share, an RMS residual above
//      max_rms_residual_m, a non-finite step, or a motion from the previous
//      pose faster than max_speed_mps / max_rotation_rate_deg_s. A lost frame
//      gets the predicted pose and becomes the new keyframe there (tracking
//      resumes on the next frame); degenerate when some direction was weak;
//      else good.
//   5. Keyframe policy: a tracked frame becomes the keyframe when its motion
//      from the keyframe exceeds keyframe_translation_m or keyframe_rotation_deg
//      or its inlier share falls below keyframe_min_inlier_share.
//
// Frames: camera optical frame; poses camera_to_map, the map gravity aligned
// when the start pose is. The trajectory starts at the pose given to the
// constructor / reset() (the first frame is "initialising" there).
//
// Contract: pure (no I/O, clock, threads or logging); every buffer is sized in
// the constructor for the intrinsics, track() never allocates. One instance
// per thread. Frames of another size: std::invalid_argument.
#pragma once

#include "odometry/degeneracy.hpp"
#include "odometry/keyframe_model.hpp"
#include "odometry/motion_model.hpp"
#include "odometry/odometry_config.hpp"
#include "odometry/odometry_types.hpp"
#include "odometry/point_to_plane.hpp"

namespace travd {

class DepthOdometry {
 public:
  // Throws std::invalid_argument on a bad config (naming the field) or intrinsics.
  DepthOdometry(const OdometryConfig& config, const Intrinsics& intrinsics,
                const CameraToMap& start_camera_to_map = CameraToMap::Identity());

  // Forget the model and velocity; the next frame initialises at start.
  void reset(const CameraToMap& start_camera_to_map);

  [[nodiscard]] OdometryResult track(const NormalImage& frame, const OdometryInput& input);

  [[nodiscard]] const OdometryConfig& config() const { return config_; }
  [[nodiscard]] const CameraToMap& keyframe_to_map() const { return keyframe_to_map_; }

 private:
  // Runs every level; leaves keyframe_from_current refined and the finest
  // level's sums and step analysis in sums_ / analysis_. Returns the number of
  // Gauss-Newton steps, or -1 when a step was not finite.
  int align(const NormalImage& frame, const OdometryInput& input, Eigen::Isometry3d& keyframe_from_current);
  // Resets the correction from the guess in the finest level's weak directions.
  void keep_guess_in_weak_directions(const Eigen::Isometry3d& guess, Eigen::Isometry3d& estimate) const;
  // Adds the gravity prior's information and gradient for the estimate.
  void add_gravity_prior(const Eigen::Vector3d& gravity_cam, const Eigen::Isometry3d& keyframe_from_current,
                         Matrix6d& information, Vector6d& gradient) const;
  [[nodiscard]] OdometryReason loss_reason(const OdometryResult& result, const Eigen::Isometry3d& motion,
                                           double timestamp_s) const;
  [[nodiscard]] bool wants_keyframe(const Eigen::Isometry3d& keyframe_from_current, double inlier_share) const;
  void take_keyframe(const NormalImage& frame, const CameraToMap& camera_to_map);

  OdometryConfig config_;
  AssociationLimits limits_;
  LocalNormals normals_;  // the odometry's own, when config.normal_window_m > 0
  KeyframeModel model_;
  CameraToMap start_ = CameraToMap::Identity();
  CameraToMap keyframe_to_map_ = CameraToMap::Identity();
  MotionModel motion_model_;  // the tracked poses since the last reset or loss
  Matrix6d previous_weak_projector_ = Matrix6d::Zero();  // the last tracked frame's weak subspace
  double last_timestamp_s_ = 0.0;
  bool initialised_ = false;
  SampleSet samples_;  // the current frame at one level's stride
  PointToPlaneSums sums_;
  Matrix6d information_ = Matrix6d::Zero();
  double rotation_scale_m_ = 1.0;
  ConstrainedStep analysis_;  // the finest level's last step
};

}  // namespace travd
