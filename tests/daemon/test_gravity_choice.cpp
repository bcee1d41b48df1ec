// choose_gravity(): the IMU first, the Kinect's accelerometer while the IMU is
// silent (flagged), the IMU's last value held otherwise (flagged), else none.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "daemon/gravity_choice.hpp"
#include "core/angles.hpp"

using travd::GravityEstimate;
using travd::GravitySource;
using travd::daemon::choose_gravity;

namespace {

GravityEstimate imu(const Eigen::Vector3d& g, bool stale) {
  GravityEstimate e;
  e.gravity_cam_mps2 = g;
  e.source = GravitySource::kOrientation;
  e.stale = stale;
  e.age_s = stale ? 2.0 : 0.01;
  return e;
}

const Eigen::Vector3d kImuGravity(0.0, 9.2, 3.4);
const Eigen::Vector3d kKinectGravity(0.1, 9.0, 3.9);

}  // namespace

TEST_CASE("a fresh IMU estimate wins over the Kinect's reading", "[daemon][gravity]") {
  const auto choice = choose_gravity(imu(kImuGravity, false), kKinectGravity, true);
  REQUIRE(choice.gravity_cam);
  CHECK(*choice.gravity_cam == kImuGravity);
  CHECK_FALSE(choice.stale);
  CHECK_FALSE(choice.from_fallback);
}

TEST_CASE("a stale IMU falls back to the Kinect's reading, flagged", "[daemon][gravity]") {
  const auto choice = choose_gravity(imu(kImuGravity, true), kKinectGravity, true);
  REQUIRE(choice.gravity_cam);
  CHECK(*choice.gravity_cam == kKinectGravity);
  CHECK(choice.stale);
  CHECK(choice.from_fallback);
}

TEST_CASE("without the fallback a stale IMU value is held, flagged", "[daemon][gravity]") {
  const auto held = choose_gravity(imu(kImuGravity, true), kKinectGravity, false);
  REQUIRE(held.gravity_cam);
  CHECK(*held.gravity_cam == kImuGravity);
  CHECK(held.stale);
  CHECK_FALSE(held.from_fallback);
  // Fallback configured but the Kinect has no valid reading this frame: hold too.
  const auto no_reading = choose_gravity(imu(kImuGravity, true), std::nullopt, true);
  REQUIRE(no_reading.gravity_cam);
  CHECK(*no_reading.gravity_cam == kImuGravity);
  CHECK(no_reading.stale);
}

TEST_CASE("no IMU message ever and no fallback reading: no gravity", "[daemon][gravity]") {
  const GravityEstimate never;  // NaN vector, kNone, stale
  const auto choice = choose_gravity(never, std::nullopt, true);
  CHECK_FALSE(choice.gravity_cam);
  CHECK(choice.stale);
  // ... but the Kinect's reading is used when there is one.
  const auto kinect = choose_gravity(never, kKinectGravity, true);
  REQUIRE(kinect.gravity_cam);
  CHECK(*kinect.gravity_cam == kKinectGravity);
  // A zero vector from the IMU is not usable gravity either.
  const auto zero = choose_gravity(imu(Eigen::Vector3d::Zero(), false), std::nullopt, false);
  CHECK_FALSE(zero.gravity_cam);
}

TEST_CASE("the mount guard passes a robot's camera and refuses upside down, rolled or over-pitched gravity",
          "[daemon][gravity]") {
  using travd::daemon::check_gravity_against_mount;
  using travd::daemon::GravityVerdict;
  const travd::daemon::MountLimits limits;  // pitch down [-30, 70], roll <= 45
  const auto gravity_at = [](double pitch_down_deg, double roll_deg) {
    const double p = travd::radians_from_degrees(pitch_down_deg), r = travd::radians_from_degrees(roll_deg);
    const double x = 9.81 * std::cos(p) * std::sin(r), y = 9.81 * std::cos(p) * std::cos(r), z = 9.81 * std::sin(p);
    return Eigen::Vector3d(x, y, z);
  };
  CHECK(check_gravity_against_mount(gravity_at(20.0, 0.0), limits).plausible());
  CHECK(check_gravity_against_mount(gravity_at(-29.0, 44.0), limits).plausible());
  CHECK(check_gravity_against_mount(gravity_at(69.0, -44.0), limits).plausible());
  const auto check20 = check_gravity_against_mount(gravity_at(20.0, 5.0), limits);
  CHECK(check20.tilt.pitch_down_deg == Approx(20.0));
  CHECK(check20.tilt.roll_deg == Approx(5.0));
  // A level camera whose accelerometer axes were mapped wrongly (x,y,z on a real Kinect) reads gravity up.
  CHECK(check_gravity_against_mount({0.0, -9.81, 0.0}, limits).verdict == GravityVerdict::kUpsideDown);
  CHECK(check_gravity_against_mount(gravity_at(20.0, 60.0), limits).verdict == GravityVerdict::kRollOutOfRange);
  CHECK(check_gravity_against_mount(gravity_at(20.0, -120.0), limits).verdict == GravityVerdict::kUpsideDown);
  CHECK(check_gravity_against_mount(gravity_at(80.0, 0.0), limits).verdict == GravityVerdict::kPitchOutOfRange);
  CHECK(check_gravity_against_mount(gravity_at(-40.0, 0.0), limits).verdict == GravityVerdict::kPitchOutOfRange);
  // The axis mix-up a mount such as "z,-x,-y" read as "x,y,z" gives: gravity along the optical axis.
  CHECK(check_gravity_against_mount({0.0, 0.0, 9.81}, limits).verdict == GravityVerdict::kPitchOutOfRange);
  CHECK(check_gravity_against_mount(Eigen::Vector3d::Zero(), limits).verdict == GravityVerdict::kUnusable);
  CHECK_FALSE(check_gravity_against_mount(Eigen::Vector3d::Constant(NAN), limits).plausible());
}
