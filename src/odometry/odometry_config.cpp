#include "odometry/odometry_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace travd {
namespace {

// NaN fails every comparison, so "!(value > lo)" also refuses NaN.
void require(bool ok, const char* field, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("odometry: ") + field + " must be " + rule);
}

}  // namespace

void validate(const OdometryConfig& c) {
  require(c.finest_stride_px >= 1 && c.finest_stride_px <= 32, "finest_stride_px", "in 1..32");
  require(c.pyramid_levels >= 1 && c.pyramid_levels <= 5, "pyramid_levels", "in 1..5");
  require(c.max_iterations_per_level >= 1 && c.max_iterations_per_level <= 100, "max_iterations_per_level",
          "in 1..100");
  require(c.model_stride_px >= 1 && c.model_stride_px <= 8, "model_stride_px", "in 1..8");
  require(c.max_correspondence_m > 0.0 && c.max_correspondence_m <= 1.0, "max_correspondence_m", "in (0, 1]");
  require(c.max_normal_angle_deg > 0.0 && c.max_normal_angle_deg <= 90.0, "max_normal_angle_deg", "in (0, 90]");
  require(c.robust_loss == RobustLoss::kHuber || c.robust_loss == RobustLoss::kTukey, "robust_loss",
          "huber or tukey");
  require(c.robust_scale_m > 0.0 && c.robust_scale_m <= 1.0, "robust_scale_m", "in (0, 1]");
  require(c.point_sigma_m > 0.0 && c.point_sigma_m <= 1.0, "point_sigma_m", "in (0, 1]");
  require(c.converged_translation_m >= 0.0 && c.converged_translation_m < 0.01, "converged_translation_m",
          "in [0, 0.01)");
  require(c.converged_rotation_deg >= 0.0 && c.converged_rotation_deg < 1.0, "converged_rotation_deg", "in [0, 1)");
  require(std::isfinite(c.gravity_sigma_deg) && c.gravity_sigma_deg <= 90.0, "gravity_sigma_deg",
          "finite and <= 90 (<= 0 disables the prior)");
  require(c.min_information_eigenvalue >= 0.0 && c.min_information_eigenvalue < 1.0, "min_information_eigenvalue",
          "in [0, 1)");
  require(c.weak_rejoin_factor >= 1.0 && c.weak_rejoin_factor <= 100.0, "weak_rejoin_factor", "in [1, 100]");
  require(c.velocity_window_frames >= 1 && c.velocity_window_frames <= 60, "velocity_window_frames", "in 1..60");
  require(c.keyframe_translation_m > 0.0 && c.keyframe_translation_m <= 10.0, "keyframe_translation_m",
          "in (0, 10]");
  require(c.keyframe_rotation_deg > 0.0 && c.keyframe_rotation_deg <= 180.0, "keyframe_rotation_deg", "in (0, 180]");
  require(c.keyframe_min_inlier_share >= 0.0 && c.keyframe_min_inlier_share <= 1.0, "keyframe_min_inlier_share",
          "in [0, 1]");
  require(c.min_inlier_share >= 0.0 && c.min_inlier_share <= c.keyframe_min_inlier_share, "min_inlier_share",
          "in [0, keyframe_min_inlier_share]");
  require(c.min_inliers >= 6, "min_inliers", ">= 6 (six unknowns)");
  require(c.max_rms_residual_m > 0.0 && c.max_rms_residual_m <= 1.0, "max_rms_residual_m", "in (0, 1]");
  require(c.max_speed_mps > 0.0 && std::isfinite(c.max_speed_mps), "max_speed_mps", "finite and > 0");
  require(c.max_rotation_rate_deg_s > 0.0 && std::isfinite(c.max_rotation_rate_deg_s), "max_rotation_rate_deg_s",
          "finite and > 0");
  require(c.min_frame_interval_s > 0.0 && c.min_frame_interval_s <= 10.0, "min_frame_interval_s", "in (0, 10]");
}

}  // namespace travd
