#include "label/labeller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/angles.hpp"

namespace travd {
namespace {

// Vehicle height (III-D) over one column's cells, lowest first.
struct KeptCells {
  float lo = std::numeric_limits<float>::quiet_NaN();  // z of the lowest kept cell
  float hi = std::numeric_limits<float>::quiet_NaN();  // z of the highest kept cell
  std::size_t top = 0;                                 // index of the highest kept cell; cells.size(): none
  bool steep = false;                                  // a kept cell's mean normal is steeper than a_max
};

KeptCells keep_below_robot_height(std::span<const GridCell> cells, std::uint32_t min_points, float robot_height,
                                  float cos_max_slope) {
  KeptCells kept;
  kept.top = cells.size();
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const GridCell& cell = cells[k];
    if (cell.point_count < min_points) continue;
    const float z = cell.mean_point_m.z();
    // First free gap taller than the robot: nothing above can touch it.
    if (!std::isnan(kept.hi) && z - kept.hi > robot_height) break;
    if (std::isnan(kept.lo)) kept.lo = z;
    kept.hi = z;
    kept.top = k;
    if (cell.normal_count > 0 && std::fabs(cell.mean_normal.z()) < cos_max_slope) kept.steep = true;
  }
  return kept;
}

}  // namespace

Labeller::Labeller(const LabelConfig& config, double cell_m)
    : config_(config),
      cell_m_(cell_m),
      cos_max_slope_(static_cast<float>(std::cos(radians_from_degrees(config.max_slope_deg)))) {
  if (!(cell_m > 0.0)) throw std::invalid_argument("labeller: cell_m must be positive");
  step_disc_ = disc_offsets(config.step_radius_m / cell_m);
  slope_cross_ = cross_offsets(config.slope_filter_arm_cells);
}

void Labeller::reserve(std::size_t max_columns) {
  kept_min_z_.reserve(max_columns + 1);
  kept_max_z_.reserve(max_columns + 1);
  steep_raw_.reserve(max_columns);
  steep_eroded_.reserve(max_columns);
  incomplete_.reserve(max_columns + 1);
}

void Labeller::label(const SparseGrid& grid, const Eigen::Vector3d& camera_position_map, FrameLabels& out,
                     std::span<const DropEdge> drops, std::span<const TruncatedColumn> truncated) {
  const std::size_t n = grid.columns().size();
  out.columns.resize(n);
  // One more: the NaN entry absent neighbours read (apply_step_rule).
  kept_min_z_.resize(n + 1);
  kept_max_z_.resize(n + 1);
  kept_min_z_[n] = kept_max_z_[n] = std::numeric_limits<float>::quiet_NaN();
  steep_raw_.resize(n);
  steep_eroded_.resize(n);
  incomplete_.resize(n + 1);

  apply_vehicle_height(grid, camera_position_map.cast<float>(), out);
  apply_step_rule(grid, out);
  if (config_.detect_drops) apply_drop_edges(grid, drops, out);
  if (config_.distrust_truncated_columns) apply_truncated_columns(grid, truncated, out);
  apply_slope_opening(grid, out);
  apply_eq11(out);
}

// Vehicle height (III-D), and the per-column inputs of the step and slope rules.
void Labeller::apply_vehicle_height(const SparseGrid& grid, const Eigen::Vector3f& camera, FrameLabels& out) {
  const auto columns = grid.columns();
  const auto robot_height = static_cast<float>(config_.robot_height_m);
  const auto min_points = static_cast<std::uint32_t>(std::max(1, config_.min_points_per_cell));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const GridColumn& column = columns[c];
    const auto cells = grid.cells_of(column);
    const KeptCells kept = keep_below_robot_height(cells, min_points, robot_height, cos_max_slope_);
    ColumnLabel& lab = out.columns[c];
    lab = ColumnLabel{};
    lab.ix = column.ix;
    lab.iy = column.iy;
    kept_min_z_[c] = kept.lo;
    kept_max_z_[c] = kept.hi;
    steep_raw_[c] = kept.steep ? 1 : 0;
    if (kept.top < cells.size()) {
      lab.kept_cells = static_cast<std::uint16_t>(std::min<std::size_t>(kept.top + 1, 0xffff));
      lab.height_m = kept.hi;
      lab.range_m = (cells[kept.top].mean_point_m - camera).norm();
      if (kept.hi - kept.lo > static_cast<float>(config_.max_step_m)) lab.reasons |= kReasonOverhang;
    }
  }
}

// Step rule (III-E), over the horizontal neighbourhood: the column is a step
// if one of its kept cells differs from a kept cell nearby by > max_step_m.
void Labeller::apply_step_rule(const SparseGrid& grid, FrameLabels& out) const {
  const auto columns = grid.columns();
  const auto max_step = static_cast<float>(config_.max_step_m);
  // Absent and unobserved neighbours read NaN (index n: label() sizes the
  // arrays n + 1), which std::min / std::max with the running value first
  // ignore: no branch per neighbour.
  const std::size_t absent = columns.size();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (!observed(c)) continue;
    float nb_lo = kept_min_z_[c], nb_hi = kept_max_z_[c];
    for_each_column_slot_at(grid, columns[c].ix, columns[c].iy, step_disc_, absent, [&](std::size_t o) {
      nb_lo = std::min(nb_lo, kept_min_z_[o]);
      nb_hi = std::max(nb_hi, kept_max_z_[o]);
    });
    if (nb_hi - kept_min_z_[c] > max_step || kept_max_z_[c] - nb_lo > max_step) {
      out.columns[c].reasons |= kReasonStep;
    }
  }
}

// The step rule across drop edges: the hidden lower level is taken to start
// in the edge's column, as close as it can be.
void Labeller::apply_drop_edges(const SparseGrid& grid, std::span<const DropEdge> drops, FrameLabels& out) const {
  const auto max_step = static_cast<float>(config_.max_step_m);
  for (const DropEdge& drop : drops) {
    for_each_column_at(grid, drop.ix, drop.iy, step_disc_, [&](std::size_t o) {
      if (!std::isnan(kept_max_z_[o]) && kept_max_z_[o] - drop.low_z_m > max_step) {
        out.columns[o].reasons |= kReasonStep | kReasonDrop;
      }
    });
  }
}

// No traversable verdict within step_radius_m of a partly seen column (or of a
// shadow edge's near column, which keeps its own height: it was seen whole).
void Labeller::apply_truncated_columns(const SparseGrid& grid, std::span<const TruncatedColumn> truncated,
                                       FrameLabels& out) {
  // The neighbourhoods' marks go to a per-column scratch with a spare entry
  // for absent neighbours (index n), then into the labels: no branch per
  // neighbour (as in apply_step_rule).
  const std::size_t n = grid.columns().size();
  std::fill(incomplete_.begin(), incomplete_.end(), std::uint8_t{0});
  for (const TruncatedColumn& t : truncated) {
    if (const std::int64_t self = grid.find_column(t.ix, t.iy); self >= 0 && !t.seen_whole) {
      out.columns[static_cast<std::size_t>(self)].reasons |= kReasonTruncated;
    }
    for_each_column_slot_at(grid, t.ix, t.iy, step_disc_, n, [&](std::size_t o) { incomplete_[o] = kReasonIncomplete; });
  }
  for (std::size_t c = 0; c < n; ++c) out.columns[c].reasons |= incomplete_[c];
}

// Slope rule (III-F): opening of the steep mask with a cross. Erosion first
// (a column stays steep only if every observed column of its cross is), then
// dilation (a column becomes steep if any observed column of its cross
// survived erosion). Unobserved columns take no part.
void Labeller::apply_slope_opening(const SparseGrid& grid, FrameLabels& out) {
  const auto columns = grid.columns();
  auto for_each_observed_in_cross = [&](std::size_t c, auto&& visit) {
    for_each_column_at(grid, columns[c].ix, columns[c].iy, slope_cross_, [&](std::size_t o) {
      if (observed(o)) visit(o);
    });
  };
  for (std::size_t c = 0; c < columns.size(); ++c) {
    std::uint8_t v = steep_raw_[c];
    if (v) for_each_observed_in_cross(c, [&](std::size_t o) { v = std::min(v, steep_raw_[o]); });
    steep_eroded_[c] = v;
  }
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (!observed(c)) continue;
    std::uint8_t v = steep_eroded_[c];
    if (!v) for_each_observed_in_cross(c, [&](std::size_t o) { v = std::max(v, steep_eroded_[o]); });
    ColumnLabel& lab = out.columns[c];
    if (steep_raw_[c]) lab.reasons |= kReasonSlopeRaw;
    if (v) lab.reasons |= kReasonSlope;
  }
}

// Eq. 11: non-traversable if either the (opened) slope or the step rule says
// so; a traversable verdict near a truncated column is inconclusive.
void Labeller::apply_eq11(FrameLabels& out) const {
  for (std::size_t c = 0; c < out.columns.size(); ++c) {
    if (!observed(c)) continue;
    ColumnLabel& lab = out.columns[c];
    lab.label = (lab.reasons & (kReasonSlope | kReasonStep)) ? Traversability::kNonTraversable
                                                             : Traversability::kTraversable;
    lab.conclusive = lab.label == Traversability::kNonTraversable || !(lab.reasons & kReasonIncomplete);
  }
}

}  // namespace travd
