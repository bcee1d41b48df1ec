#include "pipeline/engine.hpp"

#include "core/geometry.hpp"

namespace travd {

Engine::Engine(const EngineConfig& config, const Intrinsics& intrinsics, NormalsPath path)
    : intrinsics_(intrinsics),
      normal_estimator_(config.normals, intrinsics, path),
      grid_(config.grid),
      labeller_(config.label, config.grid.cell_m),
      map_(config.fuse, config.grid.cell_m),
      drop_jump_m_at_1m_(config.normals.discontinuity_jump_m_at_1m),
      max_step_m_(config.label.max_step_m) {
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  normals_.resize(intrinsics.width_px, intrinsics.height_px);
  // A frame's x-y footprint within the sensor range, in columns, with margin.
  const double extent_cells = 2.0 * config.normals.max_depth_m / config.grid.cell_m + 4.0;
  const auto max_columns = static_cast<std::size_t>(extent_cells * extent_cells);
  grid_.reserve(pixels, max_columns);
  labels_.reserve(pixels);
  labeller_.reserve(pixels);
  map_.reserve_tiles(256);
  drops_.reserve(4 * pixels);
  truncated_.reserve(4 * pixels);
}

FrameStats Engine::label_only(const DepthImage& depth, const CameraToMap& camera_to_map) {
  normal_estimator_.compute(depth, normals_);
  grid_.build(normals_.points_m, normals_.normals, camera_to_map);
  if (labeller_.config().detect_drops) {
    find_drop_edges(normals_, camera_to_map, grid_.cell_m(), max_step_m_, drop_jump_m_at_1m_, drops_);
  }
  if (labeller_.config().distrust_truncated_columns) {
    find_truncated_columns(normals_, camera_to_map, grid_.cell_m(), truncated_);
  }
  labeller_.label(grid_, camera_to_map.translation(), labels_, drops_, truncated_);
  // Counted from the cells (thousands) rather than the pixels (hundreds of thousands).
  FrameStats stats;
  for (const GridCell& cell : grid_.cells()) {
    stats.valid_points += cell.point_count;
    stats.valid_normals += cell.normal_count;
  }
  stats.columns = labels_.columns.size();
  for (const ColumnLabel& c : labels_.columns) {
    stats.non_traversable_columns += c.label == Traversability::kNonTraversable ? 1u : 0u;
  }
  return stats;
}

FrameStats Engine::process(const DepthImage& depth, const CameraToMap& camera_to_map) {
  const FrameStats stats = label_only(depth, camera_to_map);
  map_.integrate(labels_);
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
    const auto column = grid.find_column(grid.cell_index(p.x()), grid.cell_index(p.y()));
    std::uint8_t* px = &rgb[3 * i];
    if (column < 0) continue;
    const ColumnLabel& label = labels.columns[static_cast<std::size_t>(column)];
    const auto cells = grid.cells_of(grid.columns()[static_cast<std::size_t>(column)]);
    const std::int32_t iz = grid.cell_index(p.z());
    bool kept = false;
    for (std::size_t k = 0; k < label.kept_cells && k < cells.size(); ++k) kept |= cells[k].iz == iz;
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
