// choose_gravity(): the IMU first, the Kinect's accelerometer while the IMU is
// silent (flagged), the IMU's last value held otherwise (flagged), else none.
#include <catch2/catch.hpp>

#include <limits>

#include "daemon/gravity_choice.hpp"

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
