// Test fixtures for the depth odometry: seeded random scenes of boxes on a
// floor, rendered by the simulator's ray caster and turned into NormalImages
// by the real normals stage, so tests exercise exactly the daemon's inputs.
#pragma once

#include <cmath>
#include <numbers>

#include "normals/normals.hpp"
#include "odometry/odometry_types.hpp"
#include "sim/random.hpp"
#include "sim/renderer.hpp"
#include "sim/trajectory.hpp"

namespace travd::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;

// Floor plus `boxes` axis-aligned boxes 1.2-3.5 m ahead of the origin (camera
// looking along +x), sizes and heights varying with the seed, so every
// direction of motion is observed by some face.
inline sim::Scene boxes_scene(std::uint64_t seed, int boxes = 8) {
  sim::SimRandom rng(seed);
  sim::Scene scene;
  scene.name = "odometry-boxes";
  for (int i = 0; i < boxes; ++i) {
    const double x = 1.2 + 2.3 * rng.uniform01();
    const double y = -1.2 + 2.4 * rng.uniform01();
    const double sx = 0.2 + 0.4 * rng.uniform01(), sy = 0.2 + 0.4 * rng.uniform01();
    const double h = 0.15 + 0.6 * rng.uniform01();
    scene.boxes.push_back({Eigen::Vector3d(x, y, 0.0), Eigen::Vector3d(x + sx, y + sy, h)});
  }
  return scene;
}

inline sim::Scene floor_scene() {
  sim::Scene scene;
  scene.name = "odometry-floor";
  return scene;
}

// Camera optical frame in the world: at (x, y, height), heading and pitch down.
inline CameraToMap camera_pose(double x, double y, double height_m, double heading_deg, double pitch_down_deg) {
  CameraToMap pose = CameraToMap::Identity();
  pose.linear() = sim::camera_rotation(heading_deg * kDeg, pitch_down_deg * kDeg);
  pose.translation() = Eigen::Vector3d(x, y, height_m);
  return pose;
}

// A rigid motion with a random axis and direction, of the given sizes.
inline Eigen::Isometry3d random_motion(sim::SimRandom& rng, double translation_m, double rotation_deg) {
  const Eigen::Vector3d axis = Eigen::Vector3d(rng.gaussian(), rng.gaussian(), rng.gaussian()).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(rng.gaussian(), rng.gaussian(), rng.gaussian()).normalized();
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = Eigen::AngleAxisd(rotation_deg * kDeg, axis).toRotationMatrix();
  m.translation() = translation_m * dir;
  return m;
}

// An input with only a timestamp (no priors, no gravity).
inline OdometryInput at_time(double timestamp_s) {
  OdometryInput input;
  input.timestamp_s = timestamp_s;
  return input;
}

inline double angle_deg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() / kDeg; }

// Renders a scene and computes normals. noisy: the simulator's Kinect model
// (noise, quantisation, dropouts); else ideal depth.
class OdometryRig {
 public:
  OdometryRig(const sim::Scene& scene, int width_px, int height_px, bool noisy)
      : intrinsics_(Intrinsics::kinect_default(width_px, height_px)),
        renderer_(scene, intrinsics_, kinect(noisy)),
        normals_(NormalsConfig{}, intrinsics_) {}

  const NormalImage& render(const CameraToMap& camera_to_world, std::uint64_t noise_seed = 1) {
    sim::SimRandom rng(noise_seed);
    renderer_.render(camera_to_world, rng, depth_, nullptr);
    normals_.compute(depth_, image_);
    return image_;
  }
  // Computes normals of a given depth image (e.g. a noisy copy of a render).
  const NormalImage& from_depth(const DepthImage& depth) {
    normals_.compute(depth, image_);
    return image_;
  }
  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] const DepthImage& depth() const { return depth_; }

 private:
  static sim::KinectConfig kinect(bool noisy) {
    sim::KinectConfig k;
    k.add_noise = k.quantise = k.dropouts = noisy;
    return k;
  }
  Intrinsics intrinsics_;
  sim::DepthRenderer renderer_;
  NormalEstimator normals_;
  DepthImage depth_;
  NormalImage image_;
};

}  // namespace travd::test
