// Per-frame traversability labels of the sparse grid's columns (paper III-D..F).
//
// Rules, in the map frame (z up), per column (ix, iy):
//  * Vehicle height (III-D): walk the column's cells upwards from the lowest;
//    at the first free gap taller than robot_height_m every cell above is
//    discarded (it cannot touch the robot). The rest are "kept".
//  * Step (III-E, horizontal as intended): a kept cell is a step if any kept
//    cell of any column whose centre lies within step_radius_m in x-y (its own
//    column included) differs from it in z by more than max_step_m. A 3D ball
//    of radius d = max_step_m, as printed, could never contain such a cell.
//  * Slope (III-F): a column is steep if a kept cell's mean normal makes an
//    angle of more than max_slope_deg with the vertical (|n.z| < cos a_max).
//    The steep mask is then *opened* with a cross of arm slope_filter_arm_cells
//    (erosion = min over the cross first, then dilation = max), which removes
//    strips at most 2*arm cells wide (a step's riser) and keeps real slopes.
//    As printed, Eq. 9-10 apply max then min (a closing), which would do the
//    opposite of what the text says they are for. Columns not observed in the
//    frame take no part in the min/max.
//  * Eq. 11: non-traversable = steep(opened) OR step.
//
// Each rule is a private function of its own below, applied by label() in the
// order above; the neighbourhoods they visit are those of label/neighbourhood.hpp.
//
// Contract: no I/O, no clock, no threads. label() writes into a caller-owned
// FrameLabels whose buffers are reused (reserve once); nothing allocates while
// the frame fits the reservation.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "grid/sparse_grid.hpp"
#include "label/drop_edges.hpp"
#include "label/neighbourhood.hpp"

namespace travd {

struct LabelConfig {
  double robot_height_m = 0.50;
  double max_step_m = 0.10;
  double step_radius_m = 0.10;
  double max_slope_deg = 15.0;
  int slope_filter_arm_cells = 1;
  // Cells with fewer points are ignored (isolated flying pixels).
  int min_points_per_cell = 1;
  // Apply the step rule across drop edges (see drop_edges.hpp); beyond the paper.
  bool detect_drops = true;
  // No traversable verdict within step_radius_m of a column the frame saw only
  // in part (see TruncatedColumn): "no step found" there is no evidence of
  // safety. A step found is evidence whatever the neighbourhood. false: the
  // paper's behaviour.
  bool distrust_truncated_columns = true;
  // The same for both sides of a shadow edge nearer than this (see
  // find_drop_edges); 0: off. Only with distrust_truncated_columns.
  double shadow_edge_max_range_m = 3.0;
};

// Why a column is non-traversable (bit set), for diagnostics and rendering.
enum LabelReason : std::uint8_t {
  kReasonNone = 0,
  kReasonStep = 1u << 0,
  kReasonSlope = 1u << 1,
  kReasonSlopeRaw = 1u << 2,  // steep before the opening (informational)
  kReasonOverhang = 1u << 3,  // kept cells include something above the ground (niche)
  kReasonDrop = 1u << 4,      // within step_radius_m of a drop edge's hidden lower level
  kReasonIncomplete = 1u << 5,  // neighbourhood not observed enough for a traversable verdict
  kReasonTruncated = 1u << 6,   // the column itself holds a border pixel: its top may be unseen
};

struct ColumnLabel {
  std::int32_t ix = 0;
  std::int32_t iy = 0;
  Traversability label = Traversability::kTraversable;
  std::uint8_t reasons = kReasonNone;
  std::uint16_t kept_cells = 0;   // the column's lowest kept_cells cells are kept
  bool conclusive = true;         // false: traversable as far as seen, too little seen to say
  float height_m = 0.0f;          // z of the highest kept cell's mean point
  float range_m = 0.0f;           // camera to that point, for the sensor model
};

struct FrameLabels {
  std::vector<ColumnLabel> columns;  // same order as SparseGrid::columns()
  void reserve(std::size_t max_columns) { columns.reserve(max_columns); }
};

class Labeller {
 public:
  Labeller(const LabelConfig& config, double cell_m);

  void reserve(std::size_t max_columns);

  // camera_position_map: the camera centre in the map frame (for range_m).
  // drops: the frame's drop edges (ignored unless config.detect_drops);
  // truncated: its partly seen columns (ignored unless distrust_truncated_columns).
  void label(const SparseGrid& grid, const Eigen::Vector3d& camera_position_map, FrameLabels& out,
             std::span<const DropEdge> drops = {}, std::span<const TruncatedColumn> truncated = {});

  [[nodiscard]] const LabelConfig& config() const { return config_; }

 private:
  // The rules, in the order label() applies them. Each writes its reasons
  // into out.columns (index = grid column index).
  void apply_vehicle_height(const SparseGrid& grid, const Eigen::Vector3f& camera, FrameLabels& out);
  void apply_step_rule(const SparseGrid& grid, FrameLabels& out) const;
  void apply_drop_edges(const SparseGrid& grid, std::span<const DropEdge> drops, FrameLabels& out) const;
  void apply_truncated_columns(const SparseGrid& grid, std::span<const TruncatedColumn> truncated,
                               FrameLabels& out);
  void apply_slope_opening(const SparseGrid& grid, FrameLabels& out);
  void apply_eq11(FrameLabels& out) const;

  // A column with at least one kept cell (observed in this frame).
  [[nodiscard]] bool observed(std::size_t column) const { return !std::isnan(kept_min_z_[column]); }

  LabelConfig config_;
  double cell_m_;
  float cos_max_slope_;
  std::vector<ColumnOffset> step_disc_;    // columns within step_radius_m
  std::vector<ColumnOffset> slope_cross_;  // the opening's cross, centre excluded
  std::vector<float> kept_min_z_, kept_max_z_;  // per column, over kept cells; NaN: none kept
  std::vector<std::uint8_t> steep_raw_, steep_eroded_;
  std::vector<std::uint8_t> incomplete_;  // per column + 1 spare: kReasonIncomplete or 0 (apply_truncated_columns)
};

}  // namespace travd
