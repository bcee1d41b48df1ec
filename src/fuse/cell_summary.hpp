// One map cell as the map outputs publish it: its state, its probability of
// being non-traversable in steps of 1/255, and its fused surface height in
// whole mm (include/travd/travd_shm.h says what that height is).
//
// Why one function: the shared-memory window (include/travd/travd_shm.h,
// travd_shm_cell) and the UDP datagrams (include/travd/travd_udp.h,
// travd_udp_cell) carry this same 4-byte cell byte for byte, so a controller
// can use either transport with one decoder. summarize_cell() is the only
// place that turns a MapCell into those numbers, so the two cannot drift.
//
// Contract (pure; no I/O, no allocation):
//  - state is map.state_of(cell).
//  - p_non_traversable_255 is round(255 * TraversabilityMap::probability(
//    log_odds)), halves away from zero, clamped to 0..255 (NaN gives 0);
//    kProbability255Prior (128 = round(255 * 0.5)) when cell is nullptr
//    (never observed).
//  - p_non_traversable_255 is of map.published_log_odds(*cell): a cell the
//    height rules flag reads at least the upper clamp.
//  - height_mm is round(1000 * height_m) of the fused height (map_cell.hpp),
//    halves away from zero, saturated to -32767..32767 (an infinite height
//    too); kHeightMmNone (INT16_MIN, which no height rounds to) when cell is
//    nullptr, has no height sample (only seen cut by the image border) or
//    its height is NaN.
//  - CellSummarizer gives exactly summarize_cell()'s result; it only skips
//    the exp() for runs of cells with equal log-odds.
#pragma once

#include <cstdint>
#include <limits>
#include <span>

#include "fuse/traversability_map.hpp"

namespace travd {

inline constexpr std::uint8_t kProbability255Prior = 128;
inline constexpr std::int16_t kHeightMmNone = std::numeric_limits<std::int16_t>::min();

struct CellSummary {
  CellState state = CellState::kUnobserved;
  std::uint8_t p_non_traversable_255 = kProbability255Prior;
  std::int16_t height_mm = kHeightMmNone;
  friend bool operator==(const CellSummary&, const CellSummary&) = default;
};

// cell == nullptr: never observed (as TraversabilityMap::find returns it).
[[nodiscard]] CellSummary summarize_cell(const TraversabilityMap& map, const MapCell* cell);

// The summaries of a window's cells, row-major: out[row * width_cells +
// column] is summarize_cell() of cell (min_ix + column, min_iy + row), for
// out.size() / width_cells rows. One tile look-up per run of cells in a tile
// (TraversabilityMap::tile_row), not one per cell. The window must lie in the
// map's index range (as place_window() places it exactly).
void summarize_window(const TraversabilityMap& map, std::int32_t min_ix, std::int32_t min_iy, int width_cells,
                      std::span<CellSummary> out);

// For publishing whole windows: clamping makes settled cells share the
// log-odds of a bound, so remembering the last probability saves most of the
// exp() calls. One per publishing thread.
class CellSummarizer {
 public:
  [[nodiscard]] CellSummary operator()(const TraversabilityMap& map, const MapCell* cell);

 private:
  float last_log_odds_ = 0.0f;
  std::uint8_t last_p_non_traversable_255_ = kProbability255Prior;  // of last_log_odds_
};

}  // namespace travd
