// Inputs and per-frame results of the depth odometry.
//
// Twist convention (used by the information matrix and the weak directions):
// six coordinates (rx, ry, rz, tx, ty, tz), a rotation vector in radians then
// a translation in metres, both in the camera optical frame of the frame being
// tracked, applied on the left of the current-to-keyframe transform.
//
// Contract: plain values, no behaviour beyond names for printing.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>

#include "core/types.hpp"

namespace travd {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// What the caller knows besides the depth frame. All optional.
struct OdometryInput {
  double timestamp_s = 0.0;  // capture time; used for the implausible-jump rates only
  // Camera motion since the previous frame (p_previous = motion * p_current),
  // e.g. wheel odometry carried through the mount. Used as the initial guess
  // and in the weak directions of a degenerate view.
  std::optional<Eigen::Isometry3d> prior_motion;
  // Rotation-only prior (IMU gyro): R_previous_current. Ignored when
  // prior_motion is given; the translation then comes from constant velocity.
  std::optional<Eigen::Matrix3d> prior_rotation;
  // Gravity in the camera frame, pointing down (any magnitude, m/s^2 typical).
  std::optional<Eigen::Vector3d> gravity_cam;
};

enum class OdometryStatus : std::uint8_t {
  kInitialising,  // first frame (or after reset): it becomes the keyframe at the start pose
  kGood,
  kDegenerate,  // tracked, but some directions came from the prior / constant velocity
  kLost,        // not tracked: pose predicted, model re-initialised at this frame
};

enum class OdometryReason : std::uint8_t {
  kNone,
  kFirstFrame,
  kWeakDirections,    // degenerate: see weak_mask
  kTooFewPoints,      // lost: the frame has fewer valid sampled pixels than min_inliers
  kTooFewInliers,     // lost: below min_inliers or min_inlier_share
  kResidualTooHigh,   // lost: RMS point-to-plane residual above max_rms_residual_m
  kImplausibleJump,   // lost: speed or rotation rate above the limits
  kSolverFailed,      // lost: non-finite update
};

// Bits of OdometryResult::weak_mask: the twist axes (camera frame) that the
// weak subspace mostly spans (its projector's diagonal entry > 0.5).
enum WeakAxis : std::uint8_t {
  kWeakRx = 1u << 0, kWeakRy = 1u << 1, kWeakRz = 1u << 2,
  kWeakTx = 1u << 3, kWeakTy = 1u << 4, kWeakTz = 1u << 5,
};

struct OdometryResult {
  CameraToMap camera_to_map = CameraToMap::Identity();
  OdometryStatus status = OdometryStatus::kInitialising;
  OdometryReason reason = OdometryReason::kFirstFrame;
  bool new_keyframe = false;  // this frame became the model for the next ones
  double inlier_share = 0.0;  // finest level: inliers / valid sampled pixels
  int inliers = 0;
  double rms_residual_m = 0.0;  // unweighted, over the inliers
  int iterations = 0;           // Gauss-Newton steps over all levels
  // Information (1/rad^2, 1/m^2) of the final level incl. the gravity prior,
  // in the twist coordinates above: the inverse covariance of the estimate.
  Matrix6d information = Matrix6d::Zero();
  // Eigen-analysis of the scaled per-inlier information (see
  // OdometryConfig::min_information_eigenvalue): ascending eigenvalues and
  // their eigenvectors (columns, scaled coordinates); weak_count of them are
  // weak or rejoining (degeneracy.hpp), weak_mask the axes they span.
  Vector6d eigenvalues = Vector6d::Zero();
  Matrix6d eigenvectors = Matrix6d::Identity();
  int weak_count = 0;
  std::uint8_t weak_mask = 0;
  double rotation_scale_m = 1.0;  // the distance that scaled the rotations
};

[[nodiscard]] const char* to_string(OdometryStatus status);
[[nodiscard]] const char* to_string(OdometryReason reason);

}  // namespace travd
