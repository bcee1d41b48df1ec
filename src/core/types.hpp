// Plain data types shared by every stage of the traversability pipeline.
//
// Contract: these are value types with no behaviour beyond sizing. Buffers are
// sized once (resize/reserve at start-up) and then reused frame after frame, so
// the steady-state path never allocates. Units are SI and carried in names.
//
// Frames:
//   camera  - optical frame: x right, y down, z forward (metres).
//   map     - gravity aligned: z points opposite to gravity (up); x-y are the
//             pose world's x-y when poses are given.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <vector>

namespace travd {

// Pinhole intrinsics of the depth camera at a given resolution.
struct Intrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0;
  double fy_px = 525.0;
  double cx_px = 319.5;
  double cy_px = 239.5;

  // Kinect v1 defaults scaled to another resolution (320x240 halves everything).
  static Intrinsics kinect_default(int width_px, int height_px);
};

// A depth image in metres, row-major. 0 (or any non-finite value) is invalid.
struct DepthImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<float> depth_m;

  void resize(int width, int height) {
    width_px = width;
    height_px = height;
    depth_m.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
  }
  [[nodiscard]] float at(int u, int v) const {
    return depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_px) +
                   static_cast<std::size_t>(u)];
  }
  [[nodiscard]] std::size_t pixel_count() const { return depth_m.size(); }
};

// Per-pixel 3D point (camera frame) and unit surface normal (camera frame,
// oriented towards the camera). A pixel without depth has a NaN point; a pixel
// whose normal could not be estimated has a NaN normal (its point may still be
// valid and still goes into the grid).
struct NormalImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<Eigen::Vector3f> points_m;
  std::vector<Eigen::Vector3f> normals;

  void resize(int width, int height) {
    width_px = width;
    height_px = height;
    const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    points_m.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    normals.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  }
};

// Rigid transform taking camera-frame points into the map frame.
using CameraToMap = Eigen::Isometry3d;

// Per-column traversability label of one frame (Eq. 11).
enum class Traversability : std::uint8_t { kTraversable = 0, kNonTraversable = 1 };

}  // namespace travd
