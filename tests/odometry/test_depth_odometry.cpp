// Depth odometry on rendered frames: known motions recovered, a floor-only
// view degenerate with the prior kept, tracking loss flagged and recovered.
#include <catch2/catch.hpp>

#include "odometry/depth_odometry.hpp"
#include "odometry_scene.hpp"

using travd::CameraToMap;
using travd::DepthOdometry;
using travd::NormalImage;
using travd::OdometryConfig;
using travd::OdometryInput;
using travd::OdometryResult;
using travd::OdometryStatus;
using travd::test::angle_deg;
using travd::test::at_time;
using travd::test::camera_pose;

TEST_CASE("odometry: two rendered frames with a known motion, within 1 mm and 0.05 deg", "[odometry]") {
  // The normals stage's normals, and the odometry's own over 1.5 and 3 cm.
  OdometryConfig config;
  config.normal_window_m = GENERATE(0.0, 0.015, 0.03);
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    travd::sim::SimRandom rng(100 + seed);
    travd::test::OdometryRig rig(travd::test::boxes_scene(seed), 640, 480, false);
    const CameraToMap a = camera_pose(0.0, 0.0, 0.55, -10.0 + 20.0 * rng.uniform01(), 20.0);
    // Up to 3 cm and 2 deg: a robot at 0.9 m/s and 60 deg/s at 30 Hz.
    const Eigen::Isometry3d motion =
        travd::test::random_motion(rng, 0.01 + 0.02 * rng.uniform01(), 0.5 + 1.5 * rng.uniform01());
    const CameraToMap b = a * motion;
    const NormalImage frame_a = rig.render(a);
    const NormalImage frame_b = rig.render(b);

    DepthOdometry odometry(config, rig.intrinsics(), a);
    REQUIRE(odometry.track(frame_a, at_time(0.0)).status == OdometryStatus::kInitialising);
    const OdometryResult r = odometry.track(frame_b, at_time(1.0 / 30.0));
    INFO("normal_window_m " << config.normal_window_m << " seed " << seed << " status " << to_string(r.status)
                            << " reason " << to_string(r.reason) << " inliers " << r.inliers << " share "
                            << r.inlier_share << " smallest eigenvalue " << r.eigenvalues(0));
    CHECK(r.status == OdometryStatus::kGood);
    const Eigen::Isometry3d error = b.inverse() * r.camera_to_map;
    CHECK(error.translation().norm() < 0.001);
    CHECK(angle_deg(error.linear()) < 0.05);
    CHECK(r.rms_residual_m < 0.001);
    CHECK(r.inlier_share > 0.8);
  }
}

TEST_CASE("odometry: a floor-only view is degenerate and keeps the prior in the weak directions", "[odometry]") {
  travd::test::OdometryRig rig(travd::test::floor_scene(), 640, 480, false);
  travd::sim::SimRandom rng(7);
  OdometryConfig config;
  config.normal_window_m = GENERATE(0.0, 0.03);
  for (int trial = 0; trial < 3; ++trial) {
    const CameraToMap a = camera_pose(0.0, 0.0, 0.55, 360.0 * rng.uniform01(), 20.0);
    // Truth: forward 2 cm, yaw 1 deg, and a 5 mm bump up with a 0.3 deg tilt.
    const auto world_motion = [&](double forward_m, double yaw_deg, double up_m, double tilt_deg) {
      Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
      m.linear() = (Eigen::AngleAxisd(yaw_deg * travd::test::kDeg, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(tilt_deg * travd::test::kDeg, a.linear().col(0)))
                       .toRotationMatrix();
      m.translation() = Eigen::Vector3d(forward_m * a.linear()(0, 2), forward_m * a.linear()(1, 2), up_m);
      return m;
    };
    const CameraToMap b = world_motion(0.02, 1.0, 0.005, 0.3) * a;
    // Wheel odometry: 10 % long and 0.4 deg off in yaw, no bump, no tilt.
    const CameraToMap b_prior = world_motion(0.022, 1.4, 0.0, 0.0) * a;
    OdometryInput input = at_time(1.0 / 30.0);
    input.prior_motion = a.inverse() * b_prior;

    DepthOdometry odometry(config, rig.intrinsics(), a);
    (void)odometry.track(rig.render(a), at_time(0.0));
    const OdometryResult r = odometry.track(rig.render(b), input);
    INFO("normal_window_m " << config.normal_window_m << " trial " << trial << " status " << to_string(r.status)
                            << " eigenvalues " << r.eigenvalues.transpose());
    CHECK(r.status == OdometryStatus::kDegenerate);
    CHECK(r.reason == travd::OdometryReason::kWeakDirections);
    CHECK(r.weak_count == 3);
    CHECK(r.eigenvalues(2) < 0.001);
    CHECK(r.eigenvalues(3) > 0.05);
    // Weak directions (in-floor translation, yaw) from the prior...
    const Eigen::Vector3d p = r.camera_to_map.translation(), p_prior = b_prior.translation();
    CHECK((p - p_prior).head<2>().norm() < 0.0005);
    const Eigen::Vector3d fwd = r.camera_to_map.linear().col(2), fwd_prior = b_prior.linear().col(2);
    CHECK(std::abs(std::atan2(fwd.y(), fwd.x()) - std::atan2(fwd_prior.y(), fwd_prior.x())) / travd::test::kDeg <
          0.02);
    // ...the observed ones (height, tilt) from the floor.
    CHECK(std::abs(p.z() - b.translation().z()) < 0.0005);
    const Eigen::Vector3d up_cam = r.camera_to_map.linear().transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_true = b.linear().transpose() * Eigen::Vector3d::UnitZ();
    CHECK(std::acos(std::min(1.0, up_cam.dot(up_true))) / travd::test::kDeg < 0.02);
  }
}

TEST_CASE("odometry: a noisy floor-only view stays degenerate, with a margin", "[odometry]") {
  // Kinect noise spreads a little information into the floor's unobservable
  // directions, the more the noisier the normals: min_information_eigenvalue
  // must stay well above it. The odometry's own normals everywhere
  // (normal_window_m alone) do not pass this: the third weak eigenvalue
  // reaches 0.016 / 0.013 / 0.008 at 1.5 / 2 / 3 cm (docs/odometry.md). Own
  // normals only where the normals stage has none
  // (normal_keep_stage_within_deg 90) leave a floor's normals the stage's.
  OdometryConfig config;
  const bool own_in_gaps = GENERATE(false, true);
  if (own_in_gaps) {
    config.normal_window_m = 0.02;
    config.normal_keep_stage_within_deg = 90.0;
  }
  travd::test::OdometryRig rig(travd::test::floor_scene(), 640, 480, true);
  const CameraToMap a = camera_pose(0.0, 0.0, 0.55, 30.0, 20.0);
  DepthOdometry odometry(config, rig.intrinsics(), a);
  (void)odometry.track(rig.render(a, 1), at_time(0.0));
  double largest_weak = 0.0;
  for (int f = 1; f <= 20; ++f) {
    const CameraToMap b = camera_pose(0.01 * f, 0.0, 0.55, 30.0 + 0.2 * f, 20.0);
    const OdometryResult r = odometry.track(rig.render(b, static_cast<std::uint64_t>(f + 1)), at_time(f / 30.0));
    INFO("own normals in the gaps " << own_in_gaps << " frame " << f << " status " << to_string(r.status)
                                    << " eigenvalues " << r.eigenvalues.transpose());
    CHECK(r.status == OdometryStatus::kDegenerate);
    CHECK(r.weak_count == 3);
    largest_weak = std::max(largest_weak, r.eigenvalues(2));
  }
  INFO("own normals in the gaps " << own_in_gaps << " largest weak eigenvalue " << largest_weak);
  CHECK(largest_weak < 0.5 * config.min_information_eigenvalue);
}

TEST_CASE("odometry: a 1 m jump and a frame of another scene are lost, then tracking resumes", "[odometry]") {
  travd::test::OdometryRig rig(travd::test::boxes_scene(11), 640, 480, true);
  // "Another scene": something right in front of the lens (a wall 0.7 m ahead).
  travd::sim::Scene wall;
  wall.boxes.push_back({Eigen::Vector3d(0.7, -3.0, 0.0), Eigen::Vector3d(1.0, 3.0, 2.5)});
  travd::test::OdometryRig other(wall, 640, 480, true);
  const auto path = [](int i) { return camera_pose(0.01 * i, 0.0, 0.55, 0.5 * i, 20.0); };
  DepthOdometry odometry(OdometryConfig{}, rig.intrinsics(), path(0));
  const auto t = [](int i) { return at_time(i / 30.0); };
  (void)odometry.track(rig.render(path(0), 0), t(0));
  for (int i = 1; i < 4; ++i) REQUIRE(odometry.track(rig.render(path(i), i), t(i)).status == OdometryStatus::kGood);

  SECTION("the camera lifted by 1 m between two frames") {
    const CameraToMap jumped = camera_pose(0.04, 0.0, 1.55, 2.0, 20.0);
    const OdometryResult lost = odometry.track(rig.render(jumped, 4), t(4));
    INFO("reason " << to_string(lost.reason) << " share " << lost.inlier_share);
    CHECK(lost.status == OdometryStatus::kLost);
    CHECK(lost.reason == travd::OdometryReason::kTooFewInliers);
    CHECK(lost.new_keyframe);
    // The model restarts at the predicted pose; the motion after it is tracked.
    const Eigen::Isometry3d step = path(3).inverse() * path(4);
    const OdometryResult next = odometry.track(rig.render(jumped * step, 5), t(5));
    CHECK(next.status == OdometryStatus::kGood);
    const Eigen::Isometry3d measured = lost.camera_to_map.inverse() * next.camera_to_map;
    CHECK((measured.translation() - step.translation()).norm() < 0.003);
    CHECK(angle_deg(measured.linear() * step.linear().transpose()) < 0.15);
  }
  SECTION("a 1 m jump that the prior reports (and ICP confirms) is implausible at 30 Hz") {
    const CameraToMap jumped = camera_pose(1.04, 0.0, 0.55, 2.0, 20.0);
    travd::OdometryInput input = t(4);
    input.prior_motion = path(3).inverse() * jumped;
    const OdometryResult lost = odometry.track(rig.render(jumped, 4), input);
    CHECK(lost.status == OdometryStatus::kLost);
    CHECK(lost.reason == travd::OdometryReason::kImplausibleJump);
    // With the frame rate's interval stretched to 1 s the same motion is plausible.
    DepthOdometry slow(OdometryConfig{}, rig.intrinsics(), path(3));
    (void)slow.track(rig.render(path(3), 3), t(0));
    input.timestamp_s = 1.0;
    CHECK(slow.track(rig.render(jumped, 4), input).status == OdometryStatus::kGood);
  }
  SECTION("a frame of another scene") {
    const OdometryResult lost = odometry.track(other.render(path(4), 4), t(4));
    INFO("reason " << to_string(lost.reason) << " share " << lost.inlier_share << " rms " << lost.rms_residual_m);
    CHECK(lost.status == OdometryStatus::kLost);
    // Back in the first scene: lost once more against the foreign model, then good.
    CHECK(odometry.track(rig.render(path(5), 5), t(5)).status == OdometryStatus::kLost);
    const OdometryResult a = odometry.track(rig.render(path(6), 6), t(6));
    const OdometryResult b = odometry.track(rig.render(path(7), 7), t(7));
    CHECK(a.status == OdometryStatus::kGood);
    CHECK(b.status == OdometryStatus::kGood);
    const Eigen::Isometry3d measured = a.camera_to_map.inverse() * b.camera_to_map;
    const Eigen::Isometry3d truth = path(6).inverse() * path(7);
    CHECK((measured.translation() - truth.translation()).norm() < 0.003);
  }
}
