// Rendering simulated Kinect depth frames of a scene, and recording which map
// columns the camera saw (the region where the ground truth is evaluated).
//
// Contract: one ray per pixel through the pixel centre of the pinhole model
// given by Intrinsics; depth is the optical-axis depth in metres (0 = invalid)
// after the KinectModel. The coverage records the column (floor(x / cell_m),
// floor(y / cell_m)) of every noise-free hit whose optical depth is within the
// sensor's range, whether or not the pixel then dropped out (the point taken
// 0.1 mm beyond the surface, so faces on cell boundaries count for the solid). Buffers are sized
// at construction; render() does not allocate.
#pragma once

#include <cstdint>
#include <vector>

#include "core/types.hpp"
#include "sim/kinect_model.hpp"
#include "sim/raycast.hpp"

namespace travd::sim {

// A dense bitmap of map columns over a fixed box of column indices.
class CoverageMask {
 public:
  CoverageMask(double cell_m, std::int32_t min_ix, std::int32_t min_iy, std::int32_t width, std::int32_t height);

  void mark(const Eigen::Vector3d& point_m);  // points outside the box are ignored
  [[nodiscard]] bool covered(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] std::size_t covered_count() const { return covered_count_; }
  // Inclusive index bounds of the covered columns; max < min when none is.
  void covered_bounds(std::int32_t& min_ix, std::int32_t& min_iy, std::int32_t& max_ix,
                      std::int32_t& max_iy) const;
  [[nodiscard]] double cell_m() const { return cell_m_; }

 private:
  double cell_m_;
  std::int32_t min_ix_, min_iy_, width_, height_;
  std::vector<std::uint8_t> bits_;
  std::size_t covered_count_ = 0;
  std::int32_t seen_min_ix_, seen_min_iy_, seen_max_ix_, seen_max_iy_;
};

class DepthRenderer {
 public:
  DepthRenderer(const Scene& scene, const Intrinsics& intrinsics, const KinectConfig& kinect);

  // One frame seen from camera_to_world (camera optical frame in the world).
  // out is resized once to the intrinsics' size; coverage may be null.
  void render(const CameraToMap& camera_to_world, SimRandom& rng, DepthImage& out, CoverageMask* coverage);

  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] const KinectModel& kinect() const { return kinect_; }
  [[nodiscard]] const SceneRaycaster& raycaster() const { return raycaster_; }
  // No pixel can see a surface farther away than this and measure it in range.
  [[nodiscard]] double max_ray_m() const { return max_ray_m_; }

 private:
  SceneRaycaster raycaster_;
  Intrinsics intrinsics_;
  KinectModel kinect_;
  std::vector<Eigen::Vector3d> ray_cam_;  // unit ray per pixel, camera frame
  double max_ray_m_ = 0.0;                // no ray can hit a valid surface farther than this
};

}  // namespace travd::sim
