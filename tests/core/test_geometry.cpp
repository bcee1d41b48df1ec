#include <catch2/catch.hpp>

#include <cmath>

#include "core/geometry.hpp"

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
  const double pitch = 20.0 * M_PI / 180.0;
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
  const double a = 5.0 * M_PI / 180.0;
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
