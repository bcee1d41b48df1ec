// OdometryConfig validation: defaults pass, each field out of range is
// refused with its name in the message.
#include <catch2/catch.hpp>

#include <functional>
#include <limits>

#include "odometry/depth_odometry.hpp"

using travd::OdometryConfig;

TEST_CASE("odometry config: defaults are valid; each bad field is named", "[odometry][config]") {
  CHECK_NOTHROW(travd::validate(OdometryConfig{}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<const char*, std::function<void(OdometryConfig&)>>> cases = {
      {"finest_stride_px", [](OdometryConfig& c) { c.finest_stride_px = 0; }},
      {"pyramid_levels", [](OdometryConfig& c) { c.pyramid_levels = 6; }},
      {"max_iterations_per_level", [](OdometryConfig& c) { c.max_iterations_per_level = 0; }},
      {"model_stride_px", [](OdometryConfig& c) { c.model_stride_px = 9; }},
      {"max_correspondence_m", [nan](OdometryConfig& c) { c.max_correspondence_m = nan; }},
      {"max_normal_angle_deg", [](OdometryConfig& c) { c.max_normal_angle_deg = 120.0; }},
      {"robust_loss", [](OdometryConfig& c) { c.robust_loss = static_cast<travd::RobustLoss>(7); }},
      {"robust_scale_m", [](OdometryConfig& c) { c.robust_scale_m = 0.0; }},
      {"point_sigma_m", [](OdometryConfig& c) { c.point_sigma_m = -1.0; }},
      {"converged_translation_m", [](OdometryConfig& c) { c.converged_translation_m = 1.0; }},
      {"converged_rotation_deg", [](OdometryConfig& c) { c.converged_rotation_deg = -1.0; }},
      {"normal_window_m", [](OdometryConfig& c) { c.normal_window_m = 0.25; }},
      {"normal_jump_m_at_1m", [](OdometryConfig& c) { c.normal_jump_m_at_1m = 0.0; }},
      {"normal_max_half_window_px", [](OdometryConfig& c) { c.normal_max_half_window_px = 1; }},
      {"gravity_sigma_deg", [nan](OdometryConfig& c) { c.gravity_sigma_deg = nan; }},
      {"min_information_eigenvalue", [](OdometryConfig& c) { c.min_information_eigenvalue = 1.0; }},
      {"keyframe_translation_m", [](OdometryConfig& c) { c.keyframe_translation_m = 0.0; }},
      {"keyframe_rotation_deg", [](OdometryConfig& c) { c.keyframe_rotation_deg = 200.0; }},
      {"keyframe_min_inlier_share", [](OdometryConfig& c) { c.keyframe_min_inlier_share = 1.5; }},
      {"min_inlier_share", [](OdometryConfig& c) { c.min_inlier_share = 0.9; }},  // above the keyframe share
      {"min_inliers", [](OdometryConfig& c) { c.min_inliers = 5; }},
      {"max_rms_residual_m", [](OdometryConfig& c) { c.max_rms_residual_m = 0.0; }},
      {"max_speed_mps", [](OdometryConfig& c) { c.max_speed_mps = std::numeric_limits<double>::infinity(); }},
      {"max_rotation_rate_deg_s", [](OdometryConfig& c) { c.max_rotation_rate_deg_s = 0.0; }},
      {"min_frame_interval_s", [](OdometryConfig& c) { c.min_frame_interval_s = 0.0; }},
  };
  for (const auto& [field, spoil] : cases) {
    OdometryConfig config;
    spoil(config);
    INFO(field);
    CHECK_THROWS_WITH(travd::validate(config), Catch::Contains(std::string("odometry: ") + field + " must be"));
    // The odometry refuses it too, before touching the intrinsics.
    CHECK_THROWS_AS(travd::DepthOdometry(config, travd::Intrinsics{}), std::invalid_argument);
  }
}

TEST_CASE("odometry config: the message states the range as the config loader does", "[odometry][config]") {
  OdometryConfig config;
  config.max_normal_angle_deg = 120.0;
  CHECK_THROWS_WITH(travd::validate(config), "odometry: max_normal_angle_deg must be in (0.0, 90.0], got 120.0");
}

TEST_CASE("odometry: frames of another size are refused", "[odometry][config]") {
  travd::DepthOdometry odometry(OdometryConfig{}, travd::Intrinsics::kinect_default(320, 240));
  travd::NormalImage wrong;
  wrong.resize(640, 480);
  CHECK_THROWS_AS(odometry.track(wrong, travd::OdometryInput{}), std::invalid_argument);
}
