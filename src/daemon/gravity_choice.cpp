#include "daemon/gravity_choice.hpp"

#include <cmath>

namespace travd::daemon {

GravityChoice choose_gravity(const GravityEstimate& imu, const std::optional<Eigen::Vector3d>& source_gravity_cam,
                             bool fallback_to_source) noexcept {
  const bool usable = imu.gravity_cam_mps2.allFinite() && imu.gravity_cam_mps2.norm() > 0.0;
  GravityChoice choice;
  if (usable && !imu.stale) {
    choice.gravity_cam = imu.gravity_cam_mps2;
    choice.stale = false;
  } else if (fallback_to_source && source_gravity_cam) {
    choice.gravity_cam = source_gravity_cam;
    choice.from_fallback = true;
  } else if (usable) {
    choice.gravity_cam = imu.gravity_cam_mps2;
  }
  return choice;
}

const char* to_string(GravityOrigin origin) noexcept {
  switch (origin) {
    case GravityOrigin::kNone: return "none";
    case GravityOrigin::kImu: return "imu";
    case GravityOrigin::kImuHeld: return "imu_held";
    case GravityOrigin::kSource: return "source";
    case GravityOrigin::kSourceFallback: return "source_fallback";
  }
  return "?";
}

GravityOrigin origin_of(const GravityChoice& choice) noexcept {
  if (!choice.gravity_cam) return GravityOrigin::kNone;
  if (choice.from_fallback) return GravityOrigin::kSourceFallback;
  return choice.stale ? GravityOrigin::kImuHeld : GravityOrigin::kImu;
}

const char* to_string(GravityVerdict verdict) noexcept {
  switch (verdict) {
    case GravityVerdict::kPlausible: return "plausible";
    case GravityVerdict::kUpsideDown: return "upside_down";
    case GravityVerdict::kRollOutOfRange: return "roll_out_of_range";
    case GravityVerdict::kPitchOutOfRange: return "pitch_out_of_range";
    case GravityVerdict::kUnusable: return "unusable";
  }
  return "?";
}

GravityCheck check_gravity_against_mount(const Eigen::Vector3d& gravity_cam, const MountLimits& limits) noexcept {
  GravityCheck check;
  check.tilt = camera_tilt_from_gravity(gravity_cam);
  if (!std::isfinite(check.tilt.pitch_down_deg) || !std::isfinite(check.tilt.roll_deg)) return check;
  const double roll = std::abs(check.tilt.roll_deg);
  if (roll > limits.camera_roll_max_deg) {
    check.verdict = roll > 90.0 ? GravityVerdict::kUpsideDown : GravityVerdict::kRollOutOfRange;
  } else if (check.tilt.pitch_down_deg < limits.camera_pitch_down_min_deg ||
             check.tilt.pitch_down_deg > limits.camera_pitch_down_max_deg) {
    check.verdict = GravityVerdict::kPitchOutOfRange;
  } else {
    check.verdict = GravityVerdict::kPlausible;
  }
  return check;
}

}  // namespace travd::daemon
