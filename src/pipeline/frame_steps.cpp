#include "pipeline/frame_steps.hpp"

namespace travd {

std::size_t max_columns_per_frame(const NormalsConfig& normals, const GridConfig& grid) {
  const double extent_cells = 2.0 * normals.max_depth_m / grid.cell_m + 4.0;
  return static_cast<std::size_t>(extent_cells * extent_cells);
}

TraversabilityMap make_map(const EngineConfig& config) {
  TraversabilityMap map(config.fuse, config.grid.cell_m, step_limits_of(config.label));
  map.reserve_frame(max_columns_per_frame(config.normals, config.grid));
  return map;
}

NormalsStep::NormalsStep(const NormalsConfig& config, const Intrinsics& intrinsics, NormalsPath path)
    : estimator_(config, intrinsics, path) {}

LabelStep::LabelStep(const EngineConfig& config, const Intrinsics& intrinsics)
    : grid_(config.grid),
      labeller_(config.label, config.grid.cell_m),
      drop_jump_m_at_1m_(config.normals.discontinuity_jump_m_at_1m),
      max_step_m_(config.label.max_step_m),
      focal_y_px_(intrinsics.fy_px) {
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  const std::size_t max_columns = max_columns_per_frame(config.normals, config.grid);
  grid_.reserve(pixels, max_columns);
  labeller_.reserve(max_columns);
  drops_.reserve(4 * pixels);
  truncated_.reserve(4 * pixels);
}

FrameStats LabelStep::run(const NormalImage& normals, const CameraToMap& camera_to_map, FrameLabels& out,
                          FrameStepObserver* observer) {
  const auto done = [observer](FrameStep step) {
    if (observer != nullptr) observer->step_done(step);
  };
  grid_.build(normals.points_m, normals.normals, camera_to_map,
              GridImage{static_cast<std::size_t>(normals.width_px), focal_y_px_});
  done(FrameStep::kGrid);
  const LabelConfig& label = labeller_.config();
  if (label.distrust_truncated_columns) find_truncated_columns(normals, camera_to_map, grid_.cell_m(), truncated_);
  // Shadow edges come from the drop finder's pass (the labeller ignores the
  // drops when detect_drops is off).
  const bool shadows = label.distrust_truncated_columns && label.shadow_edge_max_range_m > 0.0;
  if (label.detect_drops || shadows) {
    find_drop_edges(normals, camera_to_map, grid_.cell_m(), max_step_m_, drop_jump_m_at_1m_, drops_,
                    shadows ? &truncated_ : nullptr, label.shadow_edge_max_range_m);
  }
  done(FrameStep::kRules);
  labeller_.label(grid_, camera_to_map.translation(), out, drops_, truncated_);
  done(FrameStep::kLabel);
  // Counted from the cells (thousands) rather than the pixels (hundreds of thousands).
  FrameStats stats;
  for (const GridCell& cell : grid_.cells()) {
    stats.valid_points += cell.point_count;
    stats.valid_normals += cell.normal_count;
  }
  stats.columns = out.columns.size();
  for (const ColumnLabel& c : out.columns) {
    stats.non_traversable_columns += c.label == Traversability::kNonTraversable ? 1u : 0u;
  }
  return stats;
}

}  // namespace travd
