// The whole per-frame method in one place: depth -> normals -> sparse grid ->
// labels -> fused map, single-threaded.
//
// Purpose: the replay and label commands use it directly; the daemon runs the
// same stages on separate threads and uses it as the reference of what one
// frame must produce. It owns every per-frame buffer, sized at construction for
// the given intrinsics, so process() does not allocate after the first frames.
//
// Contract: no I/O, no clock, no threads. camera_to_map must be a rigid
// transform into a gravity-aligned map frame (z up).
#pragma once

#include <cstddef>
#include <optional>

#include "fuse/traversability_map.hpp"
#include "label/labeller.hpp"
#include "normals/normals.hpp"

namespace travd {

struct EngineConfig {
  NormalsConfig normals;
  GridConfig grid;
  LabelConfig label;
  FuseConfig fuse;
};

struct FrameStats {
  std::size_t valid_points = 0;   // points that went into the grid
  std::size_t valid_normals = 0;
  std::size_t columns = 0;
  std::size_t non_traversable_columns = 0;
};

class Engine {
 public:
  Engine(const EngineConfig& config, const Intrinsics& intrinsics, NormalsPath path = NormalsPath::kSimd);

  // Labels one frame and fuses it into the map.
  FrameStats process(const DepthImage& depth, const CameraToMap& camera_to_map);
  // Labels one frame without touching the map (the single-image case).
  FrameStats label_only(const DepthImage& depth, const CameraToMap& camera_to_map);

  [[nodiscard]] const NormalImage& normals() const { return normals_; }
  [[nodiscard]] const SparseGrid& grid() const { return grid_; }
  [[nodiscard]] const FrameLabels& labels() const { return labels_; }
  [[nodiscard]] const TraversabilityMap& map() const { return map_; }
  [[nodiscard]] TraversabilityMap& map() { return map_; }
  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] NormalsPath normals_path() const { return normal_estimator_.path(); }

 private:
  Intrinsics intrinsics_;
  NormalEstimator normal_estimator_;
  SparseGrid grid_;
  Labeller labeller_;
  TraversabilityMap map_;
  NormalImage normals_;
  FrameLabels labels_;
  std::vector<DropEdge> drops_;
  std::vector<TruncatedColumn> truncated_;
  double drop_jump_m_at_1m_;
  double max_step_m_;
};

// Camera-to-map transform from gravity alone: camera at the map origin, map z
// opposite to gravity, map x the camera's horizontal forward direction.
std::optional<CameraToMap> camera_to_map_from_gravity(const Eigen::Vector3d& gravity_cam);

// Fig. 1: each pixel coloured by its column's label (green traversable, red
// not), grey where the point was discarded by the vehicle-height rule, black
// without depth. rgb is resized to 3 * width * height.
void render_frame_labels(const Engine& engine, const CameraToMap& camera_to_map, std::vector<std::uint8_t>& rgb);

}  // namespace travd
