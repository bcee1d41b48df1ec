// Gravity from decoded Xsens messages: quaternion geometry against closed-form
// rotations, low-pass decay against the exponential it implements, source
// selection and staleness.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "acquire/xsens_can.hpp"
#include "core/error.hpp"
#include "core/angles.hpp"

using travd::GravityEstimator;
using travd::GravityEstimatorConfig;
using travd::GravitySource;
using travd::XsensAcceleration;
using travd::XsensQuaternion;
using travd::XsensStatusWord;

namespace {

constexpr double kG = 9.81;

double rad(double deg) { return travd::radians_from_degrees(deg); }

XsensQuaternion quaternion(const Eigen::Quaterniond& q) { return XsensQuaternion{q}; }
XsensAcceleration acceleration(const Eigen::Vector3d& f) { return XsensAcceleration{f}; }

// The usual mount: IMU x forward, y left, z up; camera optical x right,
// y down, z forward.
Eigen::Matrix3d forward_left_up_to_optical() {
  Eigen::Matrix3d r;
  r << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  return r;
}

}  // namespace

TEST_CASE("level IMU with identity mount gives world gravity", "[imu][gravity]") {
  GravityEstimator estimator;
  estimator.update(quaternion(Eigen::Quaterniond::Identity()), 1.0);
  const auto estimate = estimator.estimate(1.0);
  CHECK(estimate.source == GravitySource::kOrientation);
  CHECK_FALSE(estimate.stale);
  CHECK(estimate.gravity_cam_mps2.x() == Approx(0.0).margin(1e-12));
  CHECK(estimate.gravity_cam_mps2.y() == Approx(0.0).margin(1e-12));
  CHECK(estimate.gravity_cam_mps2.z() == Approx(-kG));
}

TEST_CASE("roll about x matches the closed form (0, -g sin, -g cos)", "[imu][gravity]") {
  const double roll_deg = GENERATE(-170.0, -90.0, -30.0, 12.5, 45.0, 90.0, 135.0);
  GravityEstimator estimator;
  estimator.update(quaternion(Eigen::Quaterniond(Eigen::AngleAxisd(rad(roll_deg), Eigen::Vector3d::UnitX()))), 0.0);
  const Eigen::Vector3d g = estimator.estimate(0.0).gravity_cam_mps2;
  CHECK(g.x() == Approx(0.0).margin(1e-9));
  CHECK(g.y() == Approx(-kG * std::sin(rad(roll_deg))).margin(1e-9));
  CHECK(g.z() == Approx(-kG * std::cos(rad(roll_deg))).margin(1e-9));
}

TEST_CASE("mount rotation carries IMU gravity into the optical frame", "[imu][gravity]") {
  GravityEstimatorConfig config;
  config.imu_to_camera_rotation = forward_left_up_to_optical();
  GravityEstimator estimator(config);

  estimator.update(quaternion(Eigen::Quaterniond::Identity()), 0.0);
  Eigen::Vector3d g = estimator.estimate(0.0).gravity_cam_mps2;
  CHECK(g.x() == Approx(0.0).margin(1e-12));
  CHECK(g.y() == Approx(kG));  // optical y points down
  CHECK(g.z() == Approx(0.0).margin(1e-12));

  // Nose down by pitch p (positive rotation about IMU y): gravity gains a
  // forward (optical +z) component g sin p.
  const double pitch_deg = 20.0;
  estimator.update(quaternion(Eigen::Quaterniond(Eigen::AngleAxisd(rad(pitch_deg), Eigen::Vector3d::UnitY()))), 0.1);
  g = estimator.estimate(0.1).gravity_cam_mps2;
  CHECK(g.x() == Approx(0.0).margin(1e-9));
  CHECK(g.y() == Approx(kG * std::cos(rad(pitch_deg))));
  CHECK(g.z() == Approx(kG * std::sin(rad(pitch_deg))));
}

TEST_CASE("yaw does not move gravity and q, -q agree", "[imu][gravity]") {
  GravityEstimatorConfig config;
  config.imu_to_camera_rotation = forward_left_up_to_optical();
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(rad(15.0), Eigen::Vector3d(1, 2, 0).normalized()));
  GravityEstimator reference(config);
  reference.update(quaternion(tilt), 0.0);
  const Eigen::Vector3d expected = reference.estimate(0.0).gravity_cam_mps2;

  for (const double yaw_deg : {-120.0, 33.0, 179.0}) {
    const Eigen::Quaterniond yawed = Eigen::Quaterniond(Eigen::AngleAxisd(rad(yaw_deg), Eigen::Vector3d::UnitZ())) * tilt;
    GravityEstimator estimator(config);
    estimator.update(quaternion(yawed), 0.0);
    CHECK(travd::angle_between_deg(estimator.estimate(0.0).gravity_cam_mps2, expected) < 1e-6);
    GravityEstimator negated(config);
    negated.update(quaternion(Eigen::Quaterniond(-yawed.coeffs())), 0.0);
    CHECK(travd::angle_between_deg(negated.estimate(0.0).gravity_cam_mps2, expected) < 1e-6);
  }
}

TEST_CASE("quantised quaternion frames give gravity within 0.01 deg", "[imu][gravity]") {
  const travd::XsensCanConfig can_config;
  travd::XsensCanDecoder decoder(can_config);
  GravityEstimator estimator;
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(rad(35.0), Eigen::Vector3d::UnitZ())) *
                               Eigen::Quaterniond(Eigen::AngleAxisd(rad(-10.0), Eigen::Vector3d::UnitY())) *
                               Eigen::Quaterniond(Eigen::AngleAxisd(rad(20.0), Eigen::Vector3d::UnitX()));
  estimator.update(decoder.decode(travd::encode_xsens_quaternion(can_config, q)), 0.0);
  const Eigen::Vector3d expected = q.toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, -kG);
  CHECK(travd::angle_between_deg(estimator.estimate(0.0).gravity_cam_mps2, expected) < 0.01);
}

TEST_CASE("off-norm quaternions are rejected and counted", "[imu][gravity]") {
  GravityEstimator estimator;
  estimator.update(quaternion(Eigen::Quaterniond(0.95, 0.0, 0.0, 0.0)), 0.0);  // within 10%: normalised
  CHECK(estimator.counters().quaternions_used == 1);
  CHECK(estimator.estimate(0.0).gravity_cam_mps2.z() == Approx(-kG));

  estimator.update(quaternion(Eigen::Quaterniond(0.0, 0.5, 0.0, 0.0)), 0.1);  // would be a 180 deg roll
  estimator.update(quaternion(Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0)), 0.1);
  CHECK(estimator.counters().quaternions_rejected == 2);
  CHECK(estimator.estimate(0.1).gravity_cam_mps2.z() == Approx(-kG));
}

TEST_CASE("acceleration alone gives gravity = -specific force", "[imu][gravity][lowpass]") {
  GravityEstimatorConfig config;
  config.imu_to_camera_rotation = forward_left_up_to_optical();
  GravityEstimator estimator(config);
  estimator.update(acceleration(Eigen::Vector3d(0.0, 0.0, kG)), 0.0);  // level, at rest
  const auto estimate = estimator.estimate(0.0);
  CHECK(estimate.source == GravitySource::kAcceleration);
  CHECK_FALSE(estimate.stale);
  CHECK(estimate.gravity_cam_mps2.y() == Approx(kG));
  CHECK(estimate.gravity_cam_mps2.x() == Approx(0.0).margin(1e-12));
  CHECK(estimate.gravity_cam_mps2.z() == Approx(0.0).margin(1e-12));
  CHECK(estimator.counters().accelerations_used == 1);
}

TEST_CASE("low-pass decays as exp(-t / tau) for regular and irregular sampling", "[imu][gravity][lowpass]") {
  GravityEstimatorConfig config;
  config.acceleration_time_constant_s = 0.2;
  config.stale_after_s = 1.0;
  const Eigen::Vector3d before(0.0, 0.0, kG);
  const Eigen::Vector3d after(0.0, kG, 0.0);

  const bool irregular = GENERATE(false, true);
  GravityEstimator estimator(config);
  estimator.update(acceleration(before), 0.0);
  double t = 0.0;
  for (int i = 0; i < 220; ++i) {
    t += irregular ? (i % 3 == 0 ? 0.002 : 0.013) : 0.005;
    estimator.update(acceleration(after), t);
    const Eigen::Vector3d expected_force = after + (before - after) * std::exp(-t / config.acceleration_time_constant_s);
    const Eigen::Vector3d g = estimator.estimate(t).gravity_cam_mps2;
    REQUIRE((g + expected_force).norm() < 1e-9);
  }
  // Five time constants: within 1% of the new direction.
  REQUIRE(t > 5 * config.acceleration_time_constant_s);
  CHECK(travd::angle_between_deg(estimator.estimate(t).gravity_cam_mps2, -after) < 0.6);
}

TEST_CASE("low-pass restarts from the new sample after a gap", "[imu][gravity][lowpass]") {
  GravityEstimatorConfig config;
  config.acceleration_time_constant_s = 1.0;
  config.stale_after_s = 0.3;
  GravityEstimator estimator(config);
  estimator.update(acceleration(Eigen::Vector3d(0, 0, kG)), 0.0);
  estimator.update(acceleration(Eigen::Vector3d(kG, 0, 0)), 0.5);  // gap 0.5 s > 0.3 s
  const Eigen::Vector3d g = estimator.estimate(0.5).gravity_cam_mps2;
  CHECK(g.x() == Approx(-kG));
  CHECK(g.z() == Approx(0.0).margin(1e-12));
}

TEST_CASE("the camera's orientation through the mount maps the camera's gravity to the world's", "[imu][gravity]") {
  // camera_to_world is the depth odometry's rotation prior (issue 8): it must
  // be the same rotation the gravity estimate came through, so that
  // camera_to_world * gravity_cam == world gravity for any attitude, and a
  // yaw of the IMU turns the camera about the world's vertical by that yaw.
  GravityEstimatorConfig config;
  config.imu_to_camera_rotation = forward_left_up_to_optical();
  for (const double yaw_deg : {-120.0, 0.0, 33.0}) {
    const Eigen::Quaterniond attitude =
        Eigen::Quaterniond(Eigen::AngleAxisd(rad(yaw_deg), Eigen::Vector3d::UnitZ())) *
        Eigen::Quaterniond(Eigen::AngleAxisd(rad(17.0), Eigen::Vector3d(1, 2, 0).normalized()));
    GravityEstimator estimator(config);
    estimator.update(quaternion(attitude), 0.0);
    const auto estimate = estimator.estimate(0.0);
    REQUIRE(estimate.source == GravitySource::kOrientation);
    const Eigen::Vector3d world_g = estimate.camera_to_world * estimate.gravity_cam_mps2;
    CHECK(world_g.x() == Approx(0.0).margin(1e-9));
    CHECK(world_g.y() == Approx(0.0).margin(1e-9));
    CHECK(world_g.z() == Approx(-kG));
    // The camera's optical axis (z) in the world is the IMU's forward (x).
    const Eigen::Vector3d forward = estimate.camera_to_world * Eigen::Vector3d::UnitZ();
    CHECK((forward - attitude * Eigen::Vector3d::UnitX()).norm() < 1e-9);
  }
  // Without quaternions there is no orientation: identity, unused.
  GravityEstimator acceleration_only(config);
  acceleration_only.update(acceleration(Eigen::Vector3d(0, 0, kG)), 0.0);
  const auto estimate = acceleration_only.estimate(0.0);
  CHECK(estimate.source == GravitySource::kAcceleration);
  CHECK(estimate.camera_to_world.isApprox(Eigen::Quaterniond::Identity()));
}

TEST_CASE("orientation is preferred; acceleration takes over when quaternions stop", "[imu][gravity][source]") {
  GravityEstimatorConfig config;
  config.stale_after_s = 0.2;
  config.acceleration_time_constant_s = 0.01;
  GravityEstimator estimator(config);
  const Eigen::Quaterniond rolled(Eigen::AngleAxisd(rad(30.0), Eigen::Vector3d::UnitX()));
  double t = 0.0;
  for (; t < 0.5; t += 0.01) {
    estimator.update(quaternion(rolled), t);
    estimator.update(acceleration(Eigen::Vector3d(0, 0, kG)), t);  // disagrees on purpose
  }
  auto estimate = estimator.estimate(t);
  CHECK(estimate.source == GravitySource::kOrientation);
  CHECK(travd::angle_between_deg(estimate.gravity_cam_mps2, Eigen::Vector3d(0, 0, -kG)) == Approx(30.0));

  const double last_quaternion_s = t - 0.01;
  for (; t < 1.0; t += 0.01) estimator.update(acceleration(Eigen::Vector3d(0, 0, kG)), t);
  REQUIRE(t - last_quaternion_s > config.stale_after_s);
  estimate = estimator.estimate(t);
  CHECK(estimate.source == GravitySource::kAcceleration);
  CHECK_FALSE(estimate.stale);
  CHECK(travd::angle_between_deg(estimate.gravity_cam_mps2, Eigen::Vector3d(0, 0, -kG)) < 1e-6);
}

TEST_CASE("an invalid orientation filter hands over to acceleration", "[imu][gravity][source]") {
  const bool required = GENERATE(true, false);
  GravityEstimatorConfig config;
  config.require_filter_valid = required;
  GravityEstimator estimator(config);
  estimator.update(quaternion(Eigen::Quaterniond(Eigen::AngleAxisd(rad(40.0), Eigen::Vector3d::UnitY()))), 0.0);
  estimator.update(acceleration(Eigen::Vector3d(0, 0, kG)), 0.0);
  estimator.update(XsensStatusWord{0x0u}, 0.0);  // FilterValid clear
  CHECK(estimator.counters().filter_invalid_status_words == 1);
  CHECK(estimator.estimate(0.0).source == (required ? GravitySource::kAcceleration : GravitySource::kOrientation));
  estimator.update(XsensStatusWord{0x2u}, 0.01);
  CHECK(estimator.estimate(0.01).source == GravitySource::kOrientation);
}

TEST_CASE("stale after stale_after_s without gravity-bearing messages", "[imu][gravity][stale]") {
  GravityEstimatorConfig config;
  config.stale_after_s = 0.25;
  GravityEstimator estimator(config);

  auto never = estimator.estimate(5.0);
  CHECK(never.stale);
  CHECK(never.source == GravitySource::kNone);
  CHECK_FALSE(never.gravity_cam_mps2.allFinite());

  estimator.update(quaternion(Eigen::Quaterniond::Identity()), 10.0);
  CHECK_FALSE(estimator.estimate(10.0 + 0.25 - 1e-6).stale);
  // Status and time frames keep flowing but carry no gravity.
  estimator.update(XsensStatusWord{0x2u}, 10.2);
  estimator.update(travd::XsensSampleTime{1000u, 0.001}, 10.2);
  const auto late = estimator.estimate(10.0 + 0.25 + 1e-6);
  CHECK(late.stale);
  CHECK(late.age_s == Approx(0.25 + 1e-6));
  // The last value is still handed out, flagged, for the caller to judge.
  CHECK(late.source == GravitySource::kOrientation);
  CHECK(late.gravity_cam_mps2.z() == Approx(-kG));
  CHECK(estimator.last_sample_time_s() == Approx(0.001));

  estimator.update(acceleration(Eigen::Vector3d(0, 0, kG)), 11.0);
  CHECK_FALSE(estimator.estimate(11.1).stale);
  CHECK(estimator.estimate(11.1).source == GravitySource::kAcceleration);
}

TEST_CASE("unusable gravity configs are rejected naming the key", "[imu][gravity][config]") {
  GravityEstimatorConfig scaled;
  scaled.imu_to_camera_rotation = 2.0 * Eigen::Matrix3d::Identity();
  CHECK_THROWS_WITH(GravityEstimator(scaled), Catch::Contains("imu_to_camera_rotation"));

  GravityEstimatorConfig mirrored;
  mirrored.imu_to_camera_rotation = Eigen::Vector3d(1, 1, -1).asDiagonal();
  CHECK_THROWS_AS(GravityEstimator(mirrored), travd::InputError);

  GravityEstimatorConfig no_tau;
  no_tau.acceleration_time_constant_s = 0.0;
  CHECK_THROWS_WITH(GravityEstimator(no_tau), Catch::Contains("acceleration_time_constant_s"));

  GravityEstimatorConfig never_stale;
  never_stale.stale_after_s = -1.0;
  CHECK_THROWS_WITH(GravityEstimator(never_stale), Catch::Contains("stale_after_s"));

  GravityEstimatorConfig no_gravity;
  no_gravity.world_gravity_mps2 = Eigen::Vector3d::Zero();
  CHECK_THROWS_WITH(GravityEstimator(no_gravity), Catch::Contains("world_gravity_mps2"));

  // Three-digit matrices from a config file are accepted and cleaned up.
  GravityEstimatorConfig rounded;
  rounded.imu_to_camera_rotation << 0.707, -0.707, 0, 0.707, 0.707, 0, 0, 0, 1;
  GravityEstimator estimator(rounded);
  CHECK(estimator.config().imu_to_camera_rotation.determinant() == Approx(1.0).margin(1e-12));
}

TEST_CASE("angle_between_deg", "[imu][gravity]") {
  CHECK(travd::angle_between_deg(Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()) == Approx(90.0));
  CHECK(travd::angle_between_deg(Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX()) == Approx(180.0));
  CHECK(travd::angle_between_deg(Eigen::Vector3d(1, 1e-7, 0), Eigen::Vector3d::UnitX()) ==
        Approx(1e-7 * 180.0 / std::numbers::pi));
  CHECK(std::isnan(travd::angle_between_deg(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX())));
}
