// Rendering whole depth frames: the optical-axis depth of the floor seen from
// a pitched camera, and the coverage the frame records.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "sim/renderer.hpp"
#include "sim/trajectory.hpp"
#include "core/angles.hpp"

TEST_CASE("sim renderer: floor depth from a pitched camera, noise-free", "[sim][renderer]") {
  // 41 x 31 puts the principal point on pixel (20, 15).
  const travd::Intrinsics k = travd::Intrinsics::kinect_default(41, 31);
  REQUIRE(k.cx_px == Approx(20.0));
  REQUIRE(k.cy_px == Approx(15.0));
  travd::sim::KinectConfig ideal;
  ideal.add_noise = ideal.quantise = ideal.dropouts = false;
  travd::sim::Scene floor_only;
  floor_only.name = "floor";
  travd::sim::DepthRenderer renderer(floor_only, k, ideal);

  travd::sim::TrajectoryConfig drive;  // 0.55 m, 20 deg down, heading +x
  const auto pose = travd::sim::trajectory_at(drive, 0.0).camera_to_world;
  travd::sim::CoverageMask coverage(0.04, -200, -200, 400, 400);
  travd::sim::SimRandom rng(1);
  travd::DepthImage depth;
  renderer.render(pose, rng, depth, &coverage);
  REQUIRE(depth.width_px == 41);
  REQUIRE(depth.height_px == 31);

  const double pitch = travd::radians_from_degrees(20.0);
  for (const int v : {0, 8, 15, 22, 30}) {
    // Ray (x, dy, 1) descends cos(p) dy + sin(p) per unit of optical depth.
    const double dy = (v - k.cy_px) / k.fy_px;
    const double expected_m = 0.55 / (std::cos(pitch) * dy + std::sin(pitch));
    const double z = expected_m >= 0.5 && expected_m <= 4.5 ? expected_m : 0.0;
    INFO("row " << v);
    CHECK(depth.at(20, v) == Approx(z).epsilon(1e-6));
  }
  CHECK(depth.at(20, 15) == Approx(0.55 / std::sin(pitch)).epsilon(1e-6));
  // The centre ray meets the floor 0.55 / tan(20 deg) = 1.511 m ahead.
  CHECK(coverage.covered(static_cast<std::int32_t>(std::floor(0.55 / std::tan(pitch) / 0.04)), 0));
  CHECK_FALSE(coverage.covered(-5, 0));  // behind the camera
  CHECK(coverage.covered_count() > 100);
}

TEST_CASE("sim renderer: a box in front hides the floor behind it", "[sim][renderer]") {
  const travd::Intrinsics k = travd::Intrinsics::kinect_default(41, 31);
  travd::sim::KinectConfig ideal;
  ideal.add_noise = ideal.quantise = ideal.dropouts = false;
  travd::sim::Scene scene;
  scene.name = "wall";
  scene.boxes.push_back(travd::sim::Box{{2.0, -3.0, 0.0}, {2.2, 3.0, 2.0}});
  travd::sim::DepthRenderer renderer(scene, k, ideal);
  travd::sim::TrajectoryConfig drive;
  drive.camera_pitch_down_deg = 0.0;
  travd::sim::SimRandom rng(1);
  travd::DepthImage depth;
  renderer.render(travd::sim::trajectory_at(drive, 0.0).camera_to_world, rng, depth, nullptr);
  // A level camera looks straight at the wall face 2 m ahead: depth 2 m on every pixel that sees it.
  CHECK(depth.at(20, 15) == Approx(2.0));
  CHECK(depth.at(0, 0) == Approx(2.0));
  CHECK(depth.at(40, 20) == Approx(2.0));
}
