#include "odometry/odometry_config.hpp"

#include <stdexcept>
#include <string>

namespace travd {
namespace {

void require(bool ok, const char* field, const std::string& rule) {
  if (!ok) throw std::invalid_argument(std::string("odometry: ") + field + " must be " + rule);
}

std::string describe(const ValueRange& range, double value) {
  return "in " + format_range(range) + ", got " + format_number(value);
}

// contains() is false for NaN, so NaN is refused too.
#define TRAVD_ODOMETRY_REQUIRE_IN_RANGE(field)                                            \
  require(odometry_range::field.contains(static_cast<double>(c.field)), #field,          \
          describe(odometry_range::field, static_cast<double>(c.field)))

}  // namespace

void validate(const OdometryConfig& c) {
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(finest_stride_px);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(pyramid_levels);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_iterations_per_level);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(model_stride_px);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_correspondence_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_normal_angle_deg);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(robust_scale_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(point_sigma_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(converged_translation_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(converged_rotation_deg);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(normal_window_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(normal_jump_m_at_1m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(normal_max_half_window_px);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(normal_keep_stage_within_deg);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(gravity_sigma_deg);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(min_information_eigenvalue);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(weak_rejoin_factor);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(velocity_window_frames);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(keyframe_translation_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(keyframe_rotation_deg);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(keyframe_min_inlier_share);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(min_inlier_share);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(min_inliers);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_rms_residual_m);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_speed_mps);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(max_rotation_rate_deg_s);
  TRAVD_ODOMETRY_REQUIRE_IN_RANGE(min_frame_interval_s);
  require(c.robust_loss == RobustLoss::kHuber || c.robust_loss == RobustLoss::kTukey, "robust_loss",
          "huber or tukey");
  require(c.min_inlier_share <= c.keyframe_min_inlier_share, "min_inlier_share", "<= keyframe_min_inlier_share");
}

#undef TRAVD_ODOMETRY_REQUIRE_IN_RANGE

}  // namespace travd
