// The simulator's wheel-odometry model: drift and scale as configured,
// seeded noise, height / roll / pitch kept from the truth.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "sim/trajectory.hpp"
#include "sim/wheel_odometry.hpp"
#include "core/angles.hpp"

using travd::sim::WheelOdometry;
using travd::sim::WheelOdometryConfig;

namespace {
// 10 s straight at 0.3 m/s, 30 Hz: 3 m.
travd::sim::TrajectoryConfig straight() { return travd::sim::TrajectoryConfig{}; }
}  // namespace

TEST_CASE("wheel odometry: noise-free drift and scale error as configured", "[sim][odometry]") {
  WheelOdometryConfig config;
  config.heading_drift_deg_per_m = 2.0;
  config.scale_error = 0.03;
  config.distance_noise_fraction = 0.0;
  config.heading_noise_deg_per_sqrt_m = 0.0;
  WheelOdometry odometry(config, travd::sim::SimRandom(1));
  const auto drive = straight();
  travd::CameraToMap first, last, truth_last;
  for (int f = 0; f <= 300; ++f) {
    const auto truth = travd::sim::trajectory_at(drive, travd::sim::frame_elapsed_s(drive, f)).camera_to_world;
    const travd::CameraToMap o = odometry.update(truth);
    if (f == 0) first = o;
    last = o;
    truth_last = truth;
  }
  CHECK(first.translation().isApprox(travd::sim::trajectory_at(drive, 0.0).camera_to_world.translation()));
  // Heading: 2 deg/m over 3 m = 6 deg to the left.
  const double heading_error = travd::sim::camera_heading_rad(last) - travd::sim::camera_heading_rad(truth_last);
  CHECK(heading_error * 180.0 / std::numbers::pi == Approx(6.0).epsilon(1e-6));
  // Path length 3 % long, bent by the drift: the chord of an arc of 3.09 m turning 6 deg.
  const double travelled = (last.translation() - first.translation()).head<2>().norm();
  const double arc = 3.0 * 1.03, turn = travd::radians_from_degrees(6.0);
  CHECK(travelled == Approx(arc * std::sin(turn / 2) / (turn / 2)).epsilon(2e-3));
  // Height, roll and pitch are the truth's: the optical axis keeps its tilt.
  CHECK(last.translation().z() == Approx(truth_last.translation().z()));
  CHECK(last.linear().col(2).z() == Approx(truth_last.linear().col(2).z()).margin(1e-12));
}

TEST_CASE("wheel odometry: the noise is seeded", "[sim][odometry]") {
  const auto drive = straight();
  const auto run = [&](std::uint64_t seed) -> Eigen::Vector3d {
    WheelOdometry odometry(WheelOdometryConfig{}, travd::sim::SimRandom(seed));
    travd::CameraToMap o = travd::CameraToMap::Identity();
    for (int f = 0; f <= 100; ++f) {
      o = odometry.update(travd::sim::trajectory_at(drive, travd::sim::frame_elapsed_s(drive, f)).camera_to_world);
    }
    return o.translation();
  };
  CHECK(run(4) == run(4));
  CHECK(run(4) != run(5));
}
