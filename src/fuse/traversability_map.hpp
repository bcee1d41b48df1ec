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
// Storage: square tiles of kTileCells^2 cells in a pool, found through an
// open-addressing table keyed by the tile index. reserve_tiles() sizes both;
// integrate() allocates only when the robot leaves the reserved area.
//
// Contract: no I/O, no clock, no threads.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "label/labeller.hpp"

namespace travd {

struct FuseConfig {
  double min_probability = 0.12;
  double max_probability = 0.97;
  double unknown_band = 0.10;
  // Ranges below this are raised to it: Eq. 13 tends to certainty as l -> 0.
  double min_range_m = 0.5;
};

enum class CellState : std::uint8_t { kUnobserved, kUnknown, kTraversable, kNonTraversable };

struct MapCell {
  float log_odds = 0.0f;        // of non-traversable
  float height_m = 0.0f;        // last observed surface height (map z)
  std::uint32_t observations = 0;
};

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

  TraversabilityMap(const FuseConfig& config, double cell_m);

  void reserve_tiles(std::size_t tiles);

  void integrate(const FrameLabels& labels);
  // One observation of one cell (the unit of integrate, exposed for tests).
  void update(std::int32_t ix, std::int32_t iy, Traversability label, double range_m, float height_m);

  [[nodiscard]] const MapCell* find(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] CellState state(std::int32_t ix, std::int32_t iy) const;
  [[nodiscard]] CellState state_of(const MapCell* cell) const;
  [[nodiscard]] static double probability(float log_odds);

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

  FuseConfig config_;
  double cell_m_;
  float min_log_odds_, max_log_odds_, unknown_log_odds_;
  std::vector<Tile> tiles_;
  std::vector<std::int32_t> slots_;  // tile index or -1; size is a power of two
  MapBounds bounds_;
  std::size_t observed_cells_ = 0;
};

}  // namespace travd
