// Depth odometry over many frames: a standing camera does not drift, the
// gravity prior holds the tilt, and nothing is allocated once warm.
#include <catch2/catch.hpp>

#include "odometry/depth_odometry.hpp"
#include "odometry_scene.hpp"
#include "support/counting_allocator.hpp"

namespace {
using namespace travd;  // NOLINT(google-build-using-namespace): a test of one namespace
using test::angle_deg;
using test::at_time;
using test::camera_pose;
}  // namespace

TEST_CASE("odometry: a standing camera does not drift over 1000 noisy frames", "[odometry][steady]") {
  // Noise-free geometry rendered once; each frame then gets fresh Kinect noise
  // and quantisation (no dropouts: they need the incidence angle).
  travd::test::OdometryRig rig(travd::test::boxes_scene(21), 320, 240, false);
  const CameraToMap pose = camera_pose(0.0, 0.0, 0.55, 5.0, 20.0);
  (void)rig.render(pose);
  const travd::DepthImage ideal = rig.depth();
  travd::sim::KinectConfig noisy_config;
  noisy_config.dropouts = false;
  const travd::sim::KinectModel kinect(noisy_config);
  const Eigen::Vector3d gravity_cam = pose.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81);

  DepthOdometry odometry(OdometryConfig{}, rig.intrinsics(), pose);
  travd::DepthImage depth = ideal;
  double worst_m = 0.0, worst_deg = 0.0, worst_tilt_deg = 0.0;
  Eigen::Vector3d mean_last_100 = Eigen::Vector3d::Zero();  // drift: the offset the noise does not average out
  int keyframes = 0, not_good = 0;
  OdometryResult r;
  for (int f = 0; f < 1000; ++f) {
    travd::sim::SimRandom rng = travd::sim::SimRandom::for_stream(5, 1, static_cast<std::uint64_t>(f));
    for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
      const double z = ideal.depth_m[i];
      depth.depth_m[i] = z > 0.0 ? static_cast<float>(kinect.measure_m(z, 0.0, rng)) : 0.0f;
    }
    travd::OdometryInput input = at_time(f / 30.0);
    // An accelerometer with 0.05 m/s^2 noise per axis.
    input.gravity_cam = gravity_cam + 0.05 * Eigen::Vector3d(rng.gaussian(), rng.gaussian(), rng.gaussian());
    r = odometry.track(rig.from_depth(depth), input);
    if (f == 0) continue;
    keyframes += r.new_keyframe ? 1 : 0;
    not_good += r.status == OdometryStatus::kGood ? 0 : 1;
    const Eigen::Isometry3d error = pose.inverse() * r.camera_to_map;
    worst_m = std::max(worst_m, error.translation().norm());
    if (f >= 900) mean_last_100 += error.translation() / 100.0;
    worst_deg = std::max(worst_deg, angle_deg(error.linear()));
    const Eigen::Vector3d down_map = r.camera_to_map.linear() * gravity_cam.normalized();
    worst_tilt_deg = std::max(worst_tilt_deg, std::acos(std::min(1.0, -down_map.z())) / travd::test::kDeg);
  }
  INFO("worst " << worst_m * 1000 << " mm, " << worst_deg << " deg, tilt " << worst_tilt_deg
                 << " deg; mean offset of the last 100 frames " << mean_last_100.norm() * 1000 << " mm");
  CHECK(not_good == 0);
  CHECK(keyframes == 0);  // every frame against the first: no chain to drift along
  // Per-frame jitter at 320x240 (4800 sampled pixels, noise ~5 mm at 2 m)...
  CHECK(worst_m < 0.004);
  CHECK(worst_deg < 0.15);
  // ...but no drift: the last 100 frames sit on the truth on average.
  CHECK(mean_last_100.norm() < 0.0005);
  CHECK(worst_tilt_deg < 0.1);
}

TEST_CASE("odometry: the gravity prior pulls a weakly observed tilt towards gravity", "[odometry][gravity]") {
  // A floor-only view with a start pose tilted 2 deg from the gravity the
  // accelerometer reports: ICP alone keeps the tilt (it matches the
  // keyframe), a strong prior (0.001 deg) moves it towards gravity.
  travd::test::OdometryRig rig(travd::test::floor_scene(), 320, 240, false);
  const CameraToMap truth = camera_pose(0.0, 0.0, 0.55, 0.0, 20.0);
  CameraToMap start = truth;
  start.linear() = Eigen::AngleAxisd(2.0 * travd::test::kDeg, Eigen::Vector3d::UnitX()) * truth.linear();
  const NormalImage frame = rig.render(truth);
  travd::OdometryInput input = at_time(1.0 / 30.0);
  input.gravity_cam = truth.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81);
  const auto tilt_after = [&](double sigma_deg) {
    OdometryConfig config;
    config.gravity_sigma_deg = sigma_deg;
    DepthOdometry odometry(config, rig.intrinsics(), start);
    (void)odometry.track(frame, at_time(0.0));
    const OdometryResult r = odometry.track(frame, input);
    const Eigen::Vector3d down_map = r.camera_to_map.linear() * input.gravity_cam->normalized();
    return std::acos(std::min(1.0, -down_map.z())) / travd::test::kDeg;
  };
  CHECK(tilt_after(0.0) == Approx(2.0).margin(0.01));  // prior off
  CHECK(tilt_after(1e-3) < 1.0);
}

TEST_CASE("odometry: no allocation per frame once warm", "[odometry][alloc]") {
  travd::test::OdometryRig rig(travd::test::boxes_scene(3), 640, 480, true);
  travd::sim::Scene wall;
  wall.boxes.push_back({Eigen::Vector3d(0.7, -3.0, 0.0), Eigen::Vector3d(1.0, 3.0, 2.5)});
  travd::test::OdometryRig other(wall, 640, 480, true);
  // 6 cm steps: a new keyframe every few frames; frame 8 shows the wall (lost).
  std::vector<NormalImage> frames;
  for (int i = 0; i < 12; ++i) {
    const CameraToMap pose = camera_pose(0.06 * i, 0.0, 0.55, 0.0, 20.0);
    frames.push_back(i == 8 ? other.render(pose, 8) : rig.render(pose, static_cast<std::uint64_t>(i)));
  }
  // The normals stage's normals, and the odometry's own (their integral images).
  OdometryConfig config;
  config.normal_window_m = GENERATE(0.0, 0.03);
  DepthOdometry odometry(config, rig.intrinsics(), camera_pose(0.0, 0.0, 0.55, 0.0, 20.0));
  for (int i = 0; i < 3; ++i) (void)odometry.track(frames[static_cast<std::size_t>(i)], at_time(i / 30.0));
  const long before = travd::test::allocation_count();
  int keyframes = 0, lost = 0;
  for (int i = 3; i < 12; ++i) {
    const OdometryResult r = odometry.track(frames[static_cast<std::size_t>(i)], at_time(i / 30.0));
    keyframes += r.new_keyframe ? 1 : 0;
    lost += r.status == OdometryStatus::kLost ? 1 : 0;
  }
  odometry.reset(CameraToMap::Identity());
  (void)odometry.track(frames[0], at_time(1.0));
  const long allocated = travd::test::allocation_count() - before;
  INFO("normal_window_m " << config.normal_window_m);  // INFO allocates: after the count
  CHECK(allocated == 0);
  CHECK(keyframes >= 3);  // the counted frames did take keyframes...
  CHECK(lost >= 1);       // ...and lost track, so those paths ran too
  // The counter itself works: a fresh odometry allocates its model.
  { DepthOdometry another(OdometryConfig{}, rig.intrinsics()); }
  CHECK(travd::test::allocation_count() > before);
}
