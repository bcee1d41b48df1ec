// The whole per-frame method on one thread: the steps of
// pipeline/frame_steps.hpp run in their order, depth -> normals -> sparse
// grid -> labels -> fused map.
//
// Purpose: the replay and label commands use it directly; the daemon runs
// the same steps on separate threads. It owns every per-frame buffer, sized
// at construction for the given intrinsics, so process() does not allocate
// after the first frames.
//
// Contract: no I/O, no clock, no threads. camera_to_map must be a rigid
// transform into a gravity-aligned map frame (z up).
#pragma once

#include <cstddef>
#include <optional>

#include "pipeline/frame_steps.hpp"

namespace travd {

class Engine {
 public:
  Engine(const EngineConfig& config, const Intrinsics& intrinsics, NormalsPath path = NormalsPath::kSimd);

  // Labels one frame and fuses it into the map.
  FrameStats process(const DepthImage& depth, const CameraToMap& camera_to_map);
  // process() in two halves, for a caller that needs the frame's points and
  // normals to find its pose (the depth odometry): compute_normals(), then
  // label_and_fuse() with the pose, which labels those normals (observer, when
  // given, hears each step after the normals finish: frame_steps.hpp).
  const NormalImage& compute_normals(const DepthImage& depth);
  FrameStats label_and_fuse(const CameraToMap& camera_to_map, FrameStepObserver* observer = nullptr);
  // Labels one frame without touching the map (the single-image case).
  FrameStats label_only(const DepthImage& depth, const CameraToMap& camera_to_map);

  [[nodiscard]] const NormalImage& normals() const { return normals_; }
  [[nodiscard]] const SparseGrid& grid() const { return label_step_.grid(); }
  [[nodiscard]] const FrameLabels& labels() const { return labels_; }
  [[nodiscard]] const TraversabilityMap& map() const { return map_; }
  [[nodiscard]] TraversabilityMap& map() { return map_; }
  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] const char* normals_kernel_name() const { return normals_step_.kernel_name(); }

 private:
  Intrinsics intrinsics_;
  NormalsStep normals_step_;
  LabelStep label_step_;
  TraversabilityMap map_;
  NormalImage normals_;
  FrameLabels labels_;
};

// Camera-to-map transform from gravity alone: camera at the map origin, map z
// opposite to gravity, map x the camera's horizontal forward direction.
std::optional<CameraToMap> camera_to_map_from_gravity(const Eigen::Vector3d& gravity_cam);

// Fig. 1: each pixel coloured by its column's label (green traversable, red
// not), grey where the point was discarded by the vehicle-height rule, black
// without depth. rgb is resized to 3 * width * height.
void render_frame_labels(const Engine& engine, const CameraToMap& camera_to_map, std::vector<std::uint8_t>& rgb);

}  // namespace travd
