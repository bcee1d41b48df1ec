#include "odometry/odometry_types.hpp"

namespace travd {

const char* to_string(OdometryStatus status) {
  switch (status) {
    case OdometryStatus::kInitialising: return "initialising";
    case OdometryStatus::kGood: return "good";
    case OdometryStatus::kDegenerate: return "degenerate";
    case OdometryStatus::kLost: return "lost";
  }
  return "unknown";
}

const char* to_string(OdometryReason reason) {
  switch (reason) {
    case OdometryReason::kNone: return "none";
    case OdometryReason::kFirstFrame: return "first_frame";
    case OdometryReason::kWeakDirections: return "weak_directions";
    case OdometryReason::kTooFewPoints: return "too_few_points";
    case OdometryReason::kTooFewInliers: return "too_few_inliers";
    case OdometryReason::kResidualTooHigh: return "residual_too_high";
    case OdometryReason::kImplausibleJump: return "implausible_jump";
    case OdometryReason::kSolverFailed: return "solver_failed";
  }
  return "unknown";
}

}  // namespace travd
