// The fused traversability map: a per-cell binary Bayes filter (paper III-G).
//
// Each map cell (x-y column of cell_m, the same discretisation as the grid)
// holds the log-odds of being non-traversable. A frame's label a in {0, 1}
// observed at range l updates it with the inverse sensor model of Eq. 13,
//   P(a | z_t) = 0.5 + (2a - 1) / (2 + l^2),   prior 0.5,
// added in log-odds (Eq. 12 in Moravec's form). The log-odds are clamped to
// [logit(min_probability), logit(max_probability)] as OctoMap does, so a cell
// that was wrong can be corrected in a bounded number of frames when the
// world changes. A cell whose probability stays within unknown_band of 0.5 is
// "unknown" (the paper's yellow).
//
// Height rules (FuseConfig::height_rules; beyond the paper): each cell also
// fuses the height of its kept surface over frames (fuse/map_cell.hpp), from
// every column the frame saw whole (not one holding a border pixel, whose
// visible part says nothing of its top). After each frame, for the cells the
// frame touched and their step_radius_m neighbourhood, a cell whose fused
// height differs by more than max_step_m from a fused neighbour within
// step_radius_m is flagged kCellFusedStep, and state_of() calls a flagged
// cell non-traversable whatever its log-odds: a final override, so that a
// step whose two sides were only ever seen in different frames (each frame
// calling its own side flat) is not outvoted by the per-frame evidence. The
// flag is recomputed from the current heights, so it clears when they settle.
// The border rule's inconclusive columns (LabelConfig::
// distrust_truncated_columns) are then decided from the fused map: their
// traversable evidence is fused once every cell within step_radius_m has a
// fused height and the column itself is not flagged, and only into a cell
// not leaning non-traversable (it fills in, never contradicts: near the
// border the normals are cut too, so a slope's foot can look flat); a wall only ever seen cut off by the
// image border has no fused height, so the floor beside it stays undecided.
//
// Storage: square tiles of kTileCells^2 cells in a pool, found through an
// open-addressing table keyed by the tile index. reserve_tiles() sizes both;
// integrate() allocates only when the robot leaves the reserved area.
//
// Contract: no I/O, no clock, no threads.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "fuse/map_cell.hpp"
#include "label/labeller.hpp"
#include "label/neighbourhood.hpp"

namespace travd {

struct FuseConfig {
  double min_probability = 0.12;
  double max_probability = 0.97;
  double unknown_band = 0.10;
  // Ranges below this are raised to it: Eq. 13 tends to certainty as l -> 0.
  double min_range_m = 0.5;
  // The height rules above (false: the per-frame labels alone, as the paper).
  bool height_rules = true;
};

// The step rule's limits, which the height rules apply to the fused heights:
// the labeller's (label.max_step_m, label.step_radius_m), one source of truth.
struct StepLimits {
  double max_step_m = LabelConfig{}.max_step_m;
  double step_radius_m = LabelConfig{}.step_radius_m;
};
[[nodiscard]] inline StepLimits step_limits_of(const LabelConfig& label) {
  return {label.max_step_m, label.step_radius_m};
}

enum class CellState : std::uint8_t { kUnobserved, kUnknown, kTraversable, kNonTraversable };

struct MapBounds {
  std::int32_t min_ix = 0, min_iy = 0, max_ix = -1, max_iy = -1;  // inclusive; empty if max < min
  [[nodiscard]] bool empty() const { return max_ix < min_ix || max_iy < min_iy; }
};

// Inverse sensor model, Eq. 13, as a probability.
double inverse_sensor_model(Traversability label, double range_m);

class TraversabilityMap {
 public:
  static constexpr int kTileShift = 6;
  static constexpr int kTileCells = 1 << kTileShift;

  TraversabilityMap(const FuseConfig& config, double cell_m, const StepLimits& limits = {});

  void reserve_tiles(std::size_t tiles);
  // Sizes the height rules' scratch for frames of up to max_columns columns
  // (a square footprint), so integrate() does not allocate for them.
  void reserve_frame(std::size_t max_columns);

  void integrate(const FrameLabels& labels);
  // One conclusive observation of one cell: its evidence and a height sample
  // (exposed for tests; the height rules run in integrate() only).
  void update(std::int32_t ix, std::int32_t iy, Traversability label, double range_m, float height_m);

  [[nodiscard]] const MapCell* find(std::int32_t ix, std::int32_t iy) const;
  // Cell (ix, iy) and the cells after it in x up to its tile's edge,
  // kTileCells - (ix mod kTileCells) of them, consecutive in memory; nullptr
  // when their tile was never touched. Unlike find(), a cell never observed
  // is returned too (observations == 0, which find() calls nullptr): for
  // walking a window with one tile look-up per run instead of one per cell.
  [[nodiscard]] const MapCell* tile_row(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] CellState state(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] CellState state_of(const MapCell* cell) const;
  [[nodiscard]] static double probability(float log_odds);
  // The log-odds a cell is published with: a cell the height rules flag is
  // raised to at least the upper clamp, so its probability agrees with its state.
  [[nodiscard]] float published_log_odds(const MapCell& cell) const;

  [[nodiscard]] MapBounds bounds() const { return bounds_; }
  [[nodiscard]] double cell_m() const { return cell_m_; }
  [[nodiscard]] std::size_t observed_cells() const { return observed_cells_; }
  [[nodiscard]] const FuseConfig& config() const { return config_; }
  void clear();

 private:
  struct Tile {
    std::int32_t tx = 0, ty = 0;
    MapCell cells[kTileCells * kTileCells];
  };
  [[nodiscard]] std::int64_t find_tile(std::int32_t tx, std::int32_t ty) const;
  std::int64_t find_or_add_tile(std::int32_t tx, std::int32_t ty);
  void rehash(std::size_t slots);
  MapCell& touch(std::int32_t ix, std::int32_t iy);  // counts the observation, grows bounds
  void add_evidence(MapCell& cell, Traversability label, double range_m);
  // Height rules (height_rules.cpp): the flags over [box] dilated by the step
  // radius; then whether a column's fused neighbourhood is complete.
  void apply_height_rules(const MapBounds& box);
  [[nodiscard]] bool neighbourhood_decided(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] MapCell* cell_at(std::int32_t ix, std::int32_t iy, std::int64_t& cached_tile);

  FuseConfig config_;
  double cell_m_;
  float min_log_odds_, max_log_odds_, unknown_log_odds_;
  std::vector<Tile> tiles_;
  std::vector<std::int32_t> slots_;  // tile index or -1; size is a power of two
  MapBounds bounds_;
  std::size_t observed_cells_ = 0;

  // Height rules.
  float max_step_m_;
  int reach_cells_;                     // floor(step_radius_m / cell_m)
  std::vector<ColumnOffset> step_disc_;  // cells within step_radius_m
  MapBounds scratch_box_;               // what heights_ covers: the frame's box dilated by 2 * reach
  std::vector<float> heights_;          // fused heights there, NaN = none
  std::vector<std::uint8_t> decided_;   // per heights_ cell: every disc cell has a height, no step
  std::vector<float> row_lo_, row_hi_;   // one row's disc minimum and maximum (apply_height_rules)
  std::vector<std::uint32_t> row_gaps_;  // ... and whether a disc cell has no height (32-bit: the lanes of the floats)
};

// Calls visit(k, cell) for every cell of the window of width_cells x
// height_cells cells from (min_ix, min_iy), row-major (k = row * width_cells
// + column), cell as find() returns it (nullptr: never observed), with one
// tile look-up per run of cells in one tile row instead of one per cell: the
// walk every whole-window output (shm, UDP, the status snapshot) makes.
template <typename Visit>
void for_each_window_cell(const TraversabilityMap& map, std::int32_t min_ix, std::int32_t min_iy, int width_cells,
                          int height_cells, Visit&& visit) {
  constexpr int kTileCells = TraversabilityMap::kTileCells;
  if (width_cells <= 0) return;
  const auto width = static_cast<std::size_t>(width_cells);
  std::size_t k = 0;
  for (int row = 0; row < height_cells; ++row) {
    const auto iy = static_cast<std::int32_t>(min_iy + static_cast<std::int64_t>(row));
    for (std::size_t column = 0; column < width;) {
      const auto ix = static_cast<std::int32_t>(min_ix + static_cast<std::int64_t>(column));
      const std::size_t run = std::min<std::size_t>(width - column, kTileCells - (ix & (kTileCells - 1)));
      const MapCell* cells = map.tile_row(ix, iy);
      for (std::size_t j = 0; j < run; ++j) visit(k++, cells != nullptr && cells[j].observations > 0 ? &cells[j] : nullptr);
      column += run;
    }
  }
}

}  // namespace travd
