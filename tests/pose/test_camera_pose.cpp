// compose_camera_to_map: analytic camera-to-map transforms for level, tilted
// and yawed cameras on a base at a known pose with a known mount.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/geometry.hpp"
#include "pose/camera_pose.hpp"

using travd::CameraToMap;
using travd::pose::CameraMount;
using travd::pose::compose_camera_to_map;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.81;

Eigen::Quaterniond yaw(double rad) { return Eigen::Quaterniond(Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ())); }

// Camera optical frame: x right, y down, z forward. A camera pitched down by
// `pitch` sees gravity tilted towards its optical axis.
Eigen::Vector3d gravity_for_pitch_down(double pitch_rad) {
  return kG * Eigen::Vector3d(0.0, std::cos(pitch_rad), std::sin(pitch_rad));
}

void check_point(const CameraToMap& camera_to_map, const Eigen::Vector3d& camera_point,
                 const Eigen::Vector3d& expected_map_point) {
  const Eigen::Vector3d p = camera_to_map * camera_point;
  INFO("camera point " << camera_point.transpose() << " -> map " << p.transpose() << ", expected "
                       << expected_map_point.transpose());
  CHECK((p - expected_map_point).norm() < 1e-12);
}

}  // namespace

TEST_CASE("a level camera on a base at the origin looks along map +x", "[camera_pose]") {
  const auto t = compose_camera_to_map(Eigen::Vector3d(0, kG, 0), Eigen::Vector3d::Zero(), yaw(0.0), CameraMount{});
  REQUIRE(t);
  check_point(*t, {0, 0, 1}, {1, 0, 0});   // forward
  check_point(*t, {1, 0, 0}, {0, -1, 0});  // right = -y (y is left)
  check_point(*t, {0, 1, 0}, {0, 0, -1});  // down
}

TEST_CASE("the mount offset is applied in the base frame", "[camera_pose]") {
  CameraMount mount;
  mount.camera_x_m = 0.2;
  mount.camera_y_m = -0.1;
  mount.camera_z_m = 0.5;
  SECTION("base heading along x") {
    const auto t = compose_camera_to_map(Eigen::Vector3d(0, kG, 0), Eigen::Vector3d(1, 2, 0), yaw(0.0), mount);
    REQUIRE(t);
    CHECK((t->translation() - Eigen::Vector3d(1.2, 1.9, 0.5)).norm() < 1e-12);
    check_point(*t, {0, 0, 1}, {2.2, 1.9, 0.5});
    check_point(*t, {1, 0, 0}, {1.2, 0.9, 0.5});
  }
  SECTION("base turned 90 degrees left") {
    const auto t = compose_camera_to_map(Eigen::Vector3d(0, kG, 0), Eigen::Vector3d(1, 2, 0), yaw(90 * kDeg), mount);
    REQUIRE(t);
    // Base forward is map +y, base left is map -x.
    CHECK((t->translation() - Eigen::Vector3d(1.1, 2.2, 0.5)).norm() < 1e-12);
    check_point(*t, {0, 0, 1}, {1.1, 3.2, 0.5});
    check_point(*t, {1, 0, 0}, {2.1, 2.2, 0.5});
  }
}

TEST_CASE("a camera pitched down keeps its tilt from gravity", "[camera_pose]") {
  const double pitch = 30 * kDeg;
  SECTION("base along x") {
    const auto t = compose_camera_to_map(gravity_for_pitch_down(pitch), Eigen::Vector3d::Zero(), yaw(0.0), CameraMount{});
    REQUIRE(t);
    check_point(*t, {0, 0, 1}, {std::cos(pitch), 0, -std::sin(pitch)});
    check_point(*t, {1, 0, 0}, {0, -1, 0});
    CHECK(travd::gravity_disagreement_deg(*t, gravity_for_pitch_down(pitch)) == Approx(0.0).margin(1e-6));
  }
  SECTION("camera mounted looking left on a base heading 45 degrees") {
    CameraMount mount;
    mount.camera_yaw_deg = 90.0;
    const auto t = compose_camera_to_map(gravity_for_pitch_down(pitch), Eigen::Vector3d(3, 0, 0), yaw(45 * kDeg), mount);
    REQUIRE(t);
    const double h = 135 * kDeg;
    check_point(*t, {0, 0, 1},
                Eigen::Vector3d(3, 0, 0) + Eigen::Vector3d(std::cos(pitch) * std::cos(h), std::cos(pitch) * std::sin(h),
                                                           -std::sin(pitch)));
    CHECK(travd::pose::camera_heading_rad(t->linear()) == Approx(h).margin(1e-12));
  }
}

TEST_CASE("only the heading of the base orientation is used", "[camera_pose]") {
  // Odometry that reports a pitched base must not tip the camera: the tilt
  // is gravity's.
  const Eigen::Quaterniond pitched =
      yaw(45 * kDeg) * Eigen::Quaterniond(Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitY()));
  CHECK(travd::pose::heading_rad(pitched) == Approx(45 * kDeg).margin(1e-12));
  const auto from_pitched = compose_camera_to_map(Eigen::Vector3d(0, kG, 0), Eigen::Vector3d::Zero(), pitched, {});
  const auto from_yaw = compose_camera_to_map(Eigen::Vector3d(0, kG, 0), Eigen::Vector3d::Zero(), yaw(45 * kDeg), {});
  REQUIRE(from_pitched);
  REQUIRE(from_yaw);
  CHECK(from_pitched->matrix().isApprox(from_yaw->matrix(), 1e-12));
  CHECK(travd::gravity_disagreement_deg(*from_pitched, Eigen::Vector3d(0, kG, 0)) == Approx(0.0).margin(1e-6));
}

TEST_CASE("unusable gravity gives no transform", "[camera_pose]") {
  CHECK_FALSE(compose_camera_to_map(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), yaw(0), {}));
  CHECK_FALSE(compose_camera_to_map(Eigen::Vector3d(0, 0, kG), Eigen::Vector3d::Zero(), yaw(0), {}));  // looking down
  CHECK_FALSE(compose_camera_to_map(Eigen::Vector3d(0, std::nan(""), 0), Eigen::Vector3d::Zero(), yaw(0), {}));
}

TEST_CASE("heading helpers", "[camera_pose]") {
  CHECK(travd::pose::heading_rad(yaw(-120 * kDeg)) == Approx(-120 * kDeg).margin(1e-12));
  CHECK(travd::pose::yaw_rotation(90 * kDeg).col(0).isApprox(Eigen::Vector3d::UnitY()));
  // Straight up: the x axis has no horizontal part.
  const Eigen::Quaterniond up(Eigen::AngleAxisd(-90 * kDeg, Eigen::Vector3d::UnitY()));
  CHECK(travd::pose::heading_rad(up) == 0.0);
}
