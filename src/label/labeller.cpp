#include "label/labeller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace travd {

Labeller::Labeller(const LabelConfig& config, double cell_m)
    : config_(config),
      cell_m_(cell_m),
      cos_max_slope_(static_cast<float>(std::cos(config.max_slope_deg * M_PI / 180.0))) {
  if (!(cell_m > 0.0)) throw std::invalid_argument("labeller: cell_m must be positive");
  // Columns whose centres lie within step_radius_m of this column's centre,
  // in whole cells: the horizontal neighbourhood of the step rule.
  const int reach = static_cast<int>(std::floor(config.step_radius_m / cell_m + 1e-9));
  const double r2 = (config.step_radius_m / cell_m) * (config.step_radius_m / cell_m) + 1e-9;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      if (dx * dx + dy * dy <= r2) {
        neighbour_dx_.push_back(static_cast<std::int8_t>(dx));
        neighbour_dy_.push_back(static_cast<std::int8_t>(dy));
      }
    }
  }
}

void Labeller::reserve(std::size_t max_columns) {
  kept_min_z_.reserve(max_columns);
  kept_max_z_.reserve(max_columns);
  steep_raw_.reserve(max_columns);
  steep_eroded_.reserve(max_columns);
}

void Labeller::label(const SparseGrid& grid, const Eigen::Vector3d& camera_position_map, FrameLabels& out,
                     std::span<const DropEdge> drops, std::span<const TruncatedColumn> truncated) {
  const auto columns = grid.columns();
  const std::size_t n = columns.size();
  out.columns.resize(n);
  kept_min_z_.resize(n);
  kept_max_z_.resize(n);
  steep_raw_.resize(n);
  steep_eroded_.resize(n);

  const auto robot_height = static_cast<float>(config_.robot_height_m);
  const auto min_points = static_cast<std::uint32_t>(std::max(1, config_.min_points_per_cell));
  const Eigen::Vector3f camera = camera_position_map.cast<float>();
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

  // Vehicle height (III-D) and the per-column inputs of the step and slope rules.
  for (std::size_t c = 0; c < n; ++c) {
    const GridColumn& column = columns[c];
    const auto cells = grid.cells_of(column);
    ColumnLabel& lab = out.columns[c];
    lab = ColumnLabel{};
    lab.ix = column.ix;
    lab.iy = column.iy;
    float lo = kNan, hi = kNan;
    bool steep = false;
    std::size_t top = cells.size();
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const GridCell& cell = cells[k];
      if (cell.point_count < min_points) continue;
      const float z = cell.mean_point_m.z();
      // First free gap taller than the robot: nothing above can touch it.
      if (!std::isnan(hi) && z - hi > robot_height) break;
      if (std::isnan(lo)) lo = z;
      hi = z;
      top = k;
      if (cell.normal_count > 0 && std::fabs(cell.mean_normal.z()) < cos_max_slope_) steep = true;
    }
    kept_min_z_[c] = lo;
    kept_max_z_[c] = hi;
    steep_raw_[c] = steep ? 1 : 0;
    if (top < cells.size()) {
      lab.kept_cells = static_cast<std::uint16_t>(std::min<std::size_t>(top + 1, 0xffff));
      lab.height_m = hi;
      lab.range_m = (cells[top].mean_point_m - camera).norm();
      if (hi - lo > static_cast<float>(config_.max_step_m)) lab.reasons |= kReasonOverhang;
    }
  }

  // Step rule (III-E), over the horizontal neighbourhood: the column is a step
  // if one of its kept cells differs from a kept cell nearby by > max_step_m.
  const auto max_step = static_cast<float>(config_.max_step_m);
  for (std::size_t c = 0; c < n; ++c) {
    if (std::isnan(kept_min_z_[c])) continue;
    float nb_lo = kept_min_z_[c], nb_hi = kept_max_z_[c];
    for (std::size_t j = 0; j < neighbour_dx_.size(); ++j) {
      const std::int64_t other = grid.find_column(columns[c].ix + neighbour_dx_[j], columns[c].iy + neighbour_dy_[j]);
      if (other < 0) continue;
      const auto o = static_cast<std::size_t>(other);
      if (std::isnan(kept_min_z_[o])) continue;
      nb_lo = std::min(nb_lo, kept_min_z_[o]);
      nb_hi = std::max(nb_hi, kept_max_z_[o]);
    }
    if (nb_hi - kept_min_z_[c] > max_step || kept_max_z_[c] - nb_lo > max_step) {
      out.columns[c].reasons |= kReasonStep;
    }
  }

  // The step rule across drop edges: the hidden lower level is taken to start
  // in the edge's column, as close as it can be.
  if (config_.detect_drops) {
    for (const DropEdge& drop : drops) {
      for (std::size_t j = 0; j < neighbour_dx_.size(); ++j) {
        const std::int64_t other = grid.find_column(drop.ix + neighbour_dx_[j], drop.iy + neighbour_dy_[j]);
        if (other < 0) continue;
        const auto o = static_cast<std::size_t>(other);
        if (!std::isnan(kept_max_z_[o]) && kept_max_z_[o] - drop.low_z_m > max_step) {
          out.columns[o].reasons |= kReasonStep | kReasonDrop;
        }
      }
    }
  }

  if (config_.distrust_truncated_columns) {
    for (const TruncatedColumn& t : truncated) {
      for (std::size_t j = 0; j < neighbour_dx_.size(); ++j) {
        const std::int64_t other = grid.find_column(t.ix + neighbour_dx_[j], t.iy + neighbour_dy_[j]);
        if (other >= 0) out.columns[static_cast<std::size_t>(other)].reasons |= kReasonIncomplete;
      }
    }
  }

  // Slope rule (III-F): opening of the steep mask with a cross. Erosion first
  // (a column stays steep only if every observed column of its cross is), then
  // dilation (a column becomes steep if any observed column of its cross
  // survived erosion).
  const int arm = config_.slope_filter_arm_cells;
  auto cross = [&](std::size_t c, auto&& visit) {
    const std::int32_t ix = columns[c].ix, iy = columns[c].iy;
    for (int d = 1; d <= arm; ++d) {
      for (const auto& [dx, dy] : {std::pair{d, 0}, std::pair{-d, 0}, std::pair{0, d}, std::pair{0, -d}}) {
        const std::int64_t other = grid.find_column(ix + dx, iy + dy);
        if (other >= 0 && !std::isnan(kept_min_z_[static_cast<std::size_t>(other)])) {
          visit(static_cast<std::size_t>(other));
        }
      }
    }
  };
  for (std::size_t c = 0; c < n; ++c) {
    std::uint8_t v = steep_raw_[c];
    if (v) cross(c, [&](std::size_t o) { v = std::min(v, steep_raw_[o]); });
    steep_eroded_[c] = v;
  }
  for (std::size_t c = 0; c < n; ++c) {
    if (std::isnan(kept_min_z_[c])) continue;
    std::uint8_t v = steep_eroded_[c];
    if (!v) cross(c, [&](std::size_t o) { v = std::max(v, steep_eroded_[o]); });
    ColumnLabel& lab = out.columns[c];
    if (steep_raw_[c]) lab.reasons |= kReasonSlopeRaw;
    if (v) lab.reasons |= kReasonSlope;
    // Eq. 11: non-traversable if either the (opened) slope or the step rule says so.
    lab.label = (lab.reasons & (kReasonSlope | kReasonStep)) ? Traversability::kNonTraversable
                                                             : Traversability::kTraversable;
    lab.conclusive = lab.label == Traversability::kNonTraversable || !(lab.reasons & kReasonIncomplete);
  }
}

}  // namespace travd
