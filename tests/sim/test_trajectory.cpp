// The simulated drive: camera pose and the accelerometer's specific force.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "core/geometry.hpp"
#include "sim/trajectory.hpp"

using travd::sim::trajectory_at;
using travd::sim::TrajectoryConfig;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

TEST_CASE("sim trajectory: optical frame axes and height", "[sim][trajectory]") {
  TrajectoryConfig config;
  config.start_heading_deg = 90.0;  // driving along +y
  config.camera_pitch_down_deg = 20.0;
  config.ground_z_m = 0.12;
  const auto s = trajectory_at(config, 0.0);
  const Eigen::Matrix3d r = s.camera_to_world.linear();
  CHECK(r.determinant() == Approx(1.0));
  CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  // Optical axis: +y pitched 20 deg down; image x: right of +y is +x... -(-x) = +x.
  CHECK((r.col(2) - Eigen::Vector3d(0, std::cos(20 * kDeg), -std::sin(20 * kDeg))).norm() < 1e-12);
  CHECK((r.col(0) - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
  CHECK(r.col(1).z() == Approx(-std::cos(20 * kDeg)));  // image down is mostly world down
  CHECK(s.camera_to_world.translation().z() == Approx(0.12 + 0.55));
}

TEST_CASE("sim trajectory: straight drive and a half circle", "[sim][trajectory]") {
  TrajectoryConfig straight;
  straight.start_xy_m = Eigen::Vector2d(1.0, 2.0);
  const auto a = trajectory_at(straight, 10.0);
  CHECK(a.camera_to_world.translation().x() == Approx(1.0 + 3.0));
  CHECK(a.camera_to_world.translation().y() == Approx(2.0));
  CHECK(a.timestamp_s == Approx(straight.start_time_s + 10.0));

  TrajectoryConfig turning;
  turning.turn_rate_deg_s = 9.0;  // half a circle in 20 s, radius 0.3 / (9 deg/s)
  const double radius_m = 0.3 / (9.0 * kDeg);
  const auto b = trajectory_at(turning, 20.0);
  CHECK(b.camera_to_world.translation().x() == Approx(0.0).margin(1e-9));
  CHECK(b.camera_to_world.translation().y() == Approx(2.0 * radius_m));
  CHECK(b.camera_to_world.linear().col(2).x() == Approx(-std::cos(20 * kDeg)));  // now facing -x
}

TEST_CASE("sim trajectory: a resting accelerometer reads +g up in the camera frame", "[sim][trajectory]") {
  TrajectoryConfig config;
  config.speed_mps = 0.0;
  config.camera_pitch_down_deg = 20.0;
  const auto s = trajectory_at(config, 3.0);
  const Eigen::Vector3d f = s.specific_force_cam_mps2;
  CHECK(f.norm() == Approx(9.81));
  CHECK(f.x() == Approx(0.0).margin(1e-12));
  CHECK(f.y() == Approx(-9.81 * std::cos(20 * kDeg)));  // up is -y (image up)...
  CHECK(f.z() == Approx(-9.81 * std::sin(20 * kDeg)));  // ...and behind a camera looking down
  // The daemon's gravity (= -f) agrees with the pose.
  CHECK(travd::gravity_disagreement_deg(s.camera_to_world, -f) == Approx(0.0).margin(1e-6));
}

TEST_CASE("sim trajectory: a turn adds the centripetal acceleration", "[sim][trajectory]") {
  TrajectoryConfig config;
  config.camera_pitch_down_deg = 0.0;
  config.turn_rate_deg_s = 10.0;  // left turn: acceleration to the left = image -x
  const auto s = trajectory_at(config, 1.0);
  const double centripetal = 0.3 * 10.0 * kDeg;
  CHECK(s.specific_force_cam_mps2.x() == Approx(-centripetal));
  CHECK(s.specific_force_cam_mps2.y() == Approx(-9.81));
}

TEST_CASE("sim trajectory: turn segments chain arcs and straights in order", "[sim][trajectory]") {
  TrajectoryConfig arc;
  arc.turn_rate_deg_s = 9.0;
  TrajectoryConfig chained;
  chained.segments = {{5.0, 9.0}, {2.0, 0.0}, {10.0, -9.0}};
  // Inside the first segment the drive is the plain arc, to the last bit.
  const auto a = trajectory_at(arc, 3.0);
  const auto b = trajectory_at(chained, 3.0);
  CHECK((a.camera_to_world.matrix() - b.camera_to_world.matrix()).norm() < 1e-12);
  CHECK((a.specific_force_cam_mps2 - b.specific_force_cam_mps2).norm() < 1e-12);
  // Then 2 s straight along the heading reached after 5 s (45 deg).
  const Eigen::Vector3d end_of_arc = trajectory_at(arc, 5.0).camera_to_world.translation();
  const auto straight = trajectory_at(chained, 6.0);
  const Eigen::Vector3d expected = end_of_arc + 0.3 * Eigen::Vector3d(std::cos(45 * kDeg), std::sin(45 * kDeg), 0.0);
  CHECK((straight.camera_to_world.translation() - expected).norm() < 1e-9);
  CHECK(straight.specific_force_cam_mps2.x() == Approx(0.0).margin(1e-9));  // no turn: no side force
  // The third segment turns right; after the segments the drive goes on straight (turn_rate_deg_s 0).
  CHECK(trajectory_at(chained, 10.0).specific_force_cam_mps2.x() > 0.0);
  const auto late_a = trajectory_at(chained, 17.0).camera_to_world;
  const auto late_b = trajectory_at(chained, 18.0).camera_to_world;
  CHECK((late_a.linear() - late_b.linear()).norm() < 1e-12);  // heading 45 - 90 = -45 deg, held
  CHECK(late_b.linear().col(2).y() == Approx(-std::sin(45 * kDeg) * std::cos(20 * kDeg)));
  // Continuous across the segment boundaries.
  for (const double t : {5.0, 7.0, 17.0}) {
    const Eigen::Vector3d before = trajectory_at(chained, t - 1e-6).camera_to_world.translation();
    const Eigen::Vector3d after = trajectory_at(chained, t + 1e-6).camera_to_world.translation();
    CHECK((before - after).norm() < 1e-6);
  }
}
