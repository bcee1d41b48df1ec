// Configuration of the depth odometry (issue 8): point-to-plane ICP of each
// frame against a keyframe, with priors, degeneracy and tracking-loss rules.
//
// Contract: plain values with SI units in their names and documented
// defaults; validate() throws std::invalid_argument naming the first field
// out of its range (odometry_range below). DepthOdometry
// validates its config in its constructor. Choices are enums, never strings.
#pragma once

#include <array>
#include <cstdint>

#include "core/enum_names.hpp"
#include "core/value_range.hpp"

namespace travd {

// Robust weight of a point-to-plane residual r with scale s = robust_scale_m.
enum class RobustLoss : std::uint8_t {
  kHuber,  // w = 1 for |r| <= s, else s / |r|: keeps every pair, bounds its pull
  kTukey,  // w = (1 - (r/s)^2)^2 for |r| < s, else 0: ignores gross outliers
};
constexpr std::array<EnumName<RobustLoss>, 2> enum_names(RobustLoss) {
  return {{{RobustLoss::kHuber, "huber"}, {RobustLoss::kTukey, "tukey"}}};
}

struct OdometryConfig {
  // --- data association and solver -------------------------------------
  // Pixel strides of the coarse-to-fine levels: the coarsest samples every
  // finest_stride_px * 2^(pyramid_levels - 1)-th pixel in u and v, the finest
  // every finest_stride_px-th. 4 at 640x480 samples 19200 pixels, ~1 ms.
  int finest_stride_px = 4;
  int pyramid_levels = 3;  // 1..5
  int max_iterations_per_level = 6;
  // Keyframe model resolution: every model_stride_px-th pixel of the keyframe
  // is kept (2: 320x240 at 640x480), so taking a keyframe copies 1.8 MB, not
  // 7.4 MB; projected pixels are rounded to the model's grid.
  int model_stride_px = 2;
  // A pair is used only when the transformed point lies within this distance
  // of the keyframe point it projects onto and their normals agree to this angle.
  double max_correspondence_m = 0.05;
  double max_normal_angle_deg = 30.0;
  RobustLoss robust_loss = RobustLoss::kHuber;
  double robust_scale_m = 0.01;
  // Standard deviation of one point-to-plane residual: scales JtWJ into an
  // information matrix (1/m^2, 1/rad^2) so the gravity prior can be weighed
  // against it. Pixels are counted as independent, which overstates the ICP's
  // information; lower gravity_sigma_deg to trust the IMU more.
  double point_sigma_m = 0.005;
  // A level stops when an update is below both of these.
  double converged_translation_m = 5e-5;
  double converged_rotation_deg = 0.005;

  // --- the odometry's own normals (local_normals.hpp) --------------------
  // Edge length of the metric window of the normals the odometry measures its
  // residuals against, computed at the pixels it reads from the points image;
  // 0 takes the normals stage's (normals.window_m, the labelling's 6 cm).
  double normal_window_m = 0.0;
  // Largest half window of those normals in pixels (a near surface's window
  // stops growing there, as the normals stage's max_half_window_px).
  int normal_max_half_window_px = 16;
  // Neighbouring taps of that window whose depths differ by more than this
  // times z^2 (z in m) mark a discontinuity: no normal there (the normals
  // stage's discontinuity_jump_m_at_1m rule).
  double normal_jump_m_at_1m = 0.03;
  // Where an own normal lies within this angle of the normals stage's, the
  // stage's is taken: on a plane its wider window is the less noisy (a
  // floor's unobservable directions stay weak); where they differ by more,
  // the wide window blends faces and the own one is taken. 0: the own
  // everywhere.
  double normal_keep_stage_within_deg = 0.0;

  // --- priors -----------------------------------------------------------
  // Gravity (when the input carries it): sigma of the camera's tilt prior
  // relative to the gravity-aligned map frame. <= 0 disables the prior.
  double gravity_sigma_deg = 1.0;

  // --- degeneracy -------------------------------------------------------
  // The information matrix is analysed per inlier, with rotations scaled by
  // the RMS distance of the inliers from the camera (a rotation of 1 rad then
  // moves points about as far as a translation of that distance), so its
  // eigenvalues lie in [0, 1]: roughly the share of inliers whose normals
  // constrain the direction. Directions below this are weak: their motion is
  // taken from the prior (or constant velocity) and the frame is degenerate.
  // Measured on simulated Kinect frames: a floor-only view's three weak
  // directions reach 2e-4 from noise alone; floor + a few boxes, >= 1.5e-3.
  double min_information_eigenvalue = 0.001;
  // Hysteresis: a direction weak in the previous frame is "rejoining" (still
  // weak for the verdict, its step ramped in) until its eigenvalue reaches
  // weak_rejoin_factor * min_information_eigenvalue (degeneracy.hpp).
  // Measured on a standing simulated Kinect whose one weak direction hovered
  // at 0.9-1.0e-3: without it the frames just above the threshold moved the
  // camera ~4 mm each and the weak frames held that (0.1 m/s of drift; with
  // it 0.4 mm ATE over 150 frames). Factors 1.5-3 gave the same trajectories
  // on a turning drive and fr1_xyz; larger flags more frames degenerate.
  double weak_rejoin_factor = 2.0;

  // --- motion model -----------------------------------------------------
  // Without a motion prior the guess (and so a degenerate view's weak
  // directions) is constant velocity per frame: the mean motion over the last
  // velocity_window_frames tracked frames (motion_model.hpp). Longer smooths
  // the noise of a standing camera, but follows a hand-held one's
  // accelerations worse: on TUM fr1_xyz a window of 0.1 s took the ATE from
  // 2.7 to 3.7 cm and 0.3 s to 4.7 cm, so the default is the last frame alone.
  int velocity_window_frames = 1;

  // --- keyframe policy --------------------------------------------------
  // The current frame becomes the keyframe (after it is tracked) when its
  // motion from the keyframe exceeds either threshold or its inlier share
  // drops below keyframe_min_inlier_share. Between keyframes every frame is
  // registered against the same model, so a standing camera cannot drift.
  double keyframe_translation_m = 0.15;
  double keyframe_rotation_deg = 10.0;
  double keyframe_min_inlier_share = 0.5;

  // --- tracking loss ----------------------------------------------------
  // Share of the valid sampled pixels (finest level) that found a pair.
  double min_inlier_share = 0.15;
  int min_inliers = 300;
  double max_rms_residual_m = 0.02;
  // Motion between consecutive frames beyond these rates (timestamps give the
  // interval, at least min_frame_interval_s) is an implausible jump.
  double max_speed_mps = 3.0;
  double max_rotation_rate_deg_s = 360.0;
  double min_frame_interval_s = 1.0 / 60.0;
};

// The valid range of each numeric field. validate() checks these and the
// daemon's TOML table ([odometry], src/config/config_table.cpp) uses them, so
// the two cannot disagree. Besides: min_inlier_share <= keyframe_min_inlier_share.
namespace odometry_range {
inline constexpr ValueRange finest_stride_px = closed(1, 32);
inline constexpr ValueRange pyramid_levels = closed(1, 5);
inline constexpr ValueRange max_iterations_per_level = closed(1, 100);
inline constexpr ValueRange model_stride_px = closed(1, 8);
inline constexpr ValueRange max_correspondence_m = open_closed(0.0, 1.0);
inline constexpr ValueRange max_normal_angle_deg = open_closed(0.0, 90.0);
inline constexpr ValueRange robust_scale_m = open_closed(0.0, 1.0);
inline constexpr ValueRange point_sigma_m = open_closed(0.0, 1.0);
inline constexpr ValueRange converged_translation_m = closed_open(0.0, 0.01);
inline constexpr ValueRange converged_rotation_deg = closed_open(0.0, 1.0);
inline constexpr ValueRange normal_window_m = closed(0.0, 0.2);
inline constexpr ValueRange normal_jump_m_at_1m = open_closed(0.0, 1.0);
inline constexpr ValueRange normal_max_half_window_px = closed(2, 16);
inline constexpr ValueRange normal_keep_stage_within_deg = closed(0.0, 90.0);
inline constexpr ValueRange gravity_sigma_deg = closed(-1.0, 90.0);
inline constexpr ValueRange min_information_eigenvalue = closed_open(0.0, 1.0);
inline constexpr ValueRange weak_rejoin_factor = closed(1.0, 100.0);
inline constexpr ValueRange velocity_window_frames = closed(1, 60);
inline constexpr ValueRange keyframe_translation_m = open_closed(0.0, 10.0);
inline constexpr ValueRange keyframe_rotation_deg = open_closed(0.0, 180.0);
inline constexpr ValueRange keyframe_min_inlier_share = closed(0.0, 1.0);
inline constexpr ValueRange min_inlier_share = closed(0.0, 1.0);
inline constexpr ValueRange min_inliers = closed(6, 10000000);
inline constexpr ValueRange max_rms_residual_m = open_closed(0.0, 1.0);
inline constexpr ValueRange max_speed_mps = open_closed(0.0, 100.0);
inline constexpr ValueRange max_rotation_rate_deg_s = open_closed(0.0, 10000.0);
inline constexpr ValueRange min_frame_interval_s = open_closed(0.0, 10.0);
}  // namespace odometry_range

// Throws std::invalid_argument naming the first field out of its range
// ("odometry: min_inliers must be in [6, 1e+07], got 5").
void validate(const OdometryConfig& config);

}  // namespace travd
