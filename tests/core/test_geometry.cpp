#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "core/geometry.hpp"
#include "core/angles.hpp"

using travd::gravity_aligned_rotation;

namespace {
double deg(double rad) { return rad * 180.0 / M_PI; }
}  // namespace

TEST_CASE("a level camera: optical axis becomes map +x, camera down becomes map -z", "[core]") {
  const auto r = gravity_aligned_rotation(Eigen::Vector3d(0, 9.81, 0));
  REQUIRE(r.has_value());
  CHECK((*r * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  CHECK((*r * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
  // Map y is to the left, so the camera's right is map -y (a right-handed frame).
  CHECK((*r * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  CHECK(r->determinant() == Approx(1.0));
}

TEST_CASE("a camera pitched down 20 degrees sees gravity tilted towards its optical axis", "[core]") {
  const double pitch = travd::radians_from_degrees(20.0);
  // Gravity in the camera frame when the optical axis points 20 deg below horizontal.
  const Eigen::Vector3d g(0, std::cos(pitch), std::sin(pitch));
  const auto r = gravity_aligned_rotation(g * 9.81);
  REQUIRE(r.has_value());
  const Eigen::Vector3d axis = *r * Eigen::Vector3d::UnitZ();
  CHECK(deg(std::asin(-axis.z())) == Approx(20.0).epsilon(1e-9));
  CHECK(axis.y() == Approx(0.0).margin(1e-12));
  CHECK((*r * g).isApprox(Eigen::Vector3d(0, 0, -1)));
}

TEST_CASE("unusable gravity vectors are refused", "[core]") {
  CHECK_FALSE(gravity_aligned_rotation(Eigen::Vector3d::Zero()).has_value());
  CHECK_FALSE(gravity_aligned_rotation(Eigen::Vector3d(0, 0, 9.81)).has_value());  // looking straight down
  CHECK_FALSE(gravity_aligned_rotation(Eigen::Vector3d(NAN, 1, 0)).has_value());
}

TEST_CASE("gravity disagreement between a pose and the accelerometer", "[core]") {
  travd::CameraToMap pose = travd::CameraToMap::Identity();
  pose.linear() = *gravity_aligned_rotation(Eigen::Vector3d(0, 1, 0));
  CHECK(travd::gravity_disagreement_deg(pose, Eigen::Vector3d(0, 9.81, 0)) == Approx(0.0).margin(1e-6));
  const double a = travd::radians_from_degrees(5.0);
  CHECK(travd::gravity_disagreement_deg(pose, Eigen::Vector3d(std::sin(a), std::cos(a), 0)) == Approx(5.0));
}

TEST_CASE("Kinect intrinsics scale with the resolution", "[core]") {
  const auto vga = travd::Intrinsics::kinect_default(640, 480);
  CHECK(vga.fx_px == 525.0);
  CHECK(vga.cx_px == 319.5);
  const auto qvga = travd::Intrinsics::kinect_default(320, 240);
  CHECK(qvga.fx_px == 262.5);
  CHECK(qvga.cx_px == 159.5);
  CHECK(qvga.cy_px == 119.5);
}

TEST_CASE("camera tilt from gravity: pitch below the horizon and roll about the optical axis", "[core]") {
  // Random attitudes: build gravity from a known pitch and roll, read them back.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pitch_deg(-85.0, 85.0), roll_deg(-179.0, 179.0), scale(0.5, 20.0);
  for (int i = 0; i < 200; ++i) {
    const double p = pitch_deg(rng), r = roll_deg(rng);
    // Level camera: gravity +y. Pitching down by p turns it towards +z;
    // rolling by r (right side down) turns it towards +x.
    const double pr = travd::radians_from_degrees(p), rr = travd::radians_from_degrees(r);
    const Eigen::Vector3d g =
        scale(rng) * Eigen::Vector3d(std::cos(pr) * std::sin(rr), std::cos(pr) * std::cos(rr), std::sin(pr));
    const travd::CameraTilt tilt = travd::camera_tilt_from_gravity(g);
    CHECK(tilt.pitch_down_deg == Approx(p).margin(1e-9));
    CHECK(tilt.roll_deg == Approx(r).margin(1e-9));
  }
  const travd::CameraTilt level = travd::camera_tilt_from_gravity({0.0, 9.81, 0.0});
  CHECK(level.pitch_down_deg == Approx(0.0).margin(1e-12));
  CHECK(level.roll_deg == Approx(0.0).margin(1e-12));
  const travd::CameraTilt upside_down = travd::camera_tilt_from_gravity({0.0, -9.81, 0.0});
  CHECK(std::abs(upside_down.roll_deg) == Approx(180.0));
  CHECK(std::isnan(travd::camera_tilt_from_gravity(Eigen::Vector3d::Zero()).pitch_down_deg));
}
