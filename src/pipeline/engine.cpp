#include "pipeline/engine.hpp"

#include "core/geometry.hpp"

namespace travd {

Engine::Engine(const EngineConfig& config, const Intrinsics& intrinsics, NormalsPath path)
    : intrinsics_(intrinsics),
      normals_step_(config.normals, intrinsics, path),
      label_step_(config, intrinsics),
      map_(make_map(config)) {
  normals_.resize(intrinsics.width_px, intrinsics.height_px);
  labels_.reserve(max_columns_per_frame(config.normals, config.grid));
  map_.reserve_tiles(256);
}

FrameStats Engine::label_only(const DepthImage& depth, const CameraToMap& camera_to_map) {
  (void)compute_normals(depth);
  return label_step_.run(normals_, camera_to_map, labels_);
}

FrameStats Engine::process(const DepthImage& depth, const CameraToMap& camera_to_map) {
  (void)compute_normals(depth);
  return label_and_fuse(camera_to_map);
}

const NormalImage& Engine::compute_normals(const DepthImage& depth) {
  normals_step_.run(depth, normals_);
  return normals_;
}

FrameStats Engine::label_and_fuse(const CameraToMap& camera_to_map, FrameStepObserver* observer) {
  const FrameStats stats = label_step_.run(normals_, camera_to_map, labels_, observer);
  fuse_step(map_, labels_);
  if (observer != nullptr) observer->step_done(FrameStep::kFuse);
  return stats;
}

std::optional<CameraToMap> camera_to_map_from_gravity(const Eigen::Vector3d& gravity_cam) {
  const auto rotation = gravity_aligned_rotation(gravity_cam);
  if (!rotation) return std::nullopt;
  CameraToMap t = CameraToMap::Identity();
  t.linear() = *rotation;
  return t;
}

void render_frame_labels(const Engine& engine, const CameraToMap& camera_to_map, std::vector<std::uint8_t>& rgb) {
  const NormalImage& normals = engine.normals();
  const SparseGrid& grid = engine.grid();
  const FrameLabels& labels = engine.labels();
  rgb.assign(normals.points_m.size() * 3, 0);
  for (std::size_t i = 0; i < normals.points_m.size(); ++i) {
    const Eigen::Vector3f& p_cam = normals.points_m[i];
    if (!p_cam.allFinite()) continue;
    const Eigen::Vector3d p = camera_to_map * p_cam.cast<double>();
    const auto ix = grid.cell_index(p.x()), iy = grid.cell_index(p.y()), iz = grid.cell_index(p.z());
    if (!ix || !iy || !iz) continue;
    const auto column = grid.find_column(*ix, *iy);
    std::uint8_t* px = &rgb[3 * i];
    if (column < 0) continue;
    const ColumnLabel& label = labels.columns[static_cast<std::size_t>(column)];
    const auto cells = grid.cells_of(grid.columns()[static_cast<std::size_t>(column)]);
    bool kept = false;
    for (std::size_t k = 0; k < label.kept_cells && k < cells.size(); ++k) kept |= cells[k].iz == *iz;
    if (!kept) {
      px[0] = px[1] = px[2] = 128;
    } else if (label.label == Traversability::kNonTraversable) {
      px[0] = 220;
      px[1] = 30;
      px[2] = 30;
    } else {
      px[0] = 30;
      px[1] = 190;
      px[2] = 60;
    }
  }
}

}  // namespace travd
