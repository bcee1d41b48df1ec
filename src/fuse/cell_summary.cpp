#include "fuse/cell_summary.hpp"

#include <algorithm>
#include <cmath>

namespace travd {
namespace {

// Rounds halves away from zero (as std::round) into [lowest, highest]; NaN
// gives lowest. Written out because std::round is a libm call and this runs
// for every published cell. Exact: inside the range the value is below 2^31
// in magnitude, so the truncation and value - truncated are exact.
std::int32_t round_clamped(double value, std::int32_t lowest, std::int32_t highest) {
  if (!(value > lowest)) return lowest;
  if (value >= highest) return highest;
  const auto truncated = static_cast<std::int32_t>(value);
  const double fraction = value - static_cast<double>(truncated);
  if (fraction >= 0.5) return truncated + 1;
  if (fraction <= -0.5) return truncated - 1;
  return truncated;
}

std::uint8_t probability_255(float log_odds) {
  return static_cast<std::uint8_t>(round_clamped(255.0 * TraversabilityMap::probability(log_odds), 0, 255));
}

std::int16_t height_mm(float height_m) {
  if (std::isnan(height_m)) return kHeightMmNone;
  // INT16_MIN means "no height", so the range is symmetric.
  constexpr std::int32_t kMaxMm = std::numeric_limits<std::int16_t>::max();
  return static_cast<std::int16_t>(round_clamped(1000.0 * static_cast<double>(height_m), -kMaxMm, kMaxMm));
}

template <typename Probability255>
CellSummary summarize_with(const TraversabilityMap& map, const MapCell* cell, Probability255&& probability_of) {
  CellSummary summary;
  summary.state = map.state_of(cell);
  if (cell == nullptr) return summary;
  summary.p_non_traversable_255 = probability_of(map.published_log_odds(*cell));
  if (cell->height_samples > 0) summary.height_mm = height_mm(cell->height_m);
  return summary;
}

}  // namespace

CellSummary summarize_cell(const TraversabilityMap& map, const MapCell* cell) {
  return summarize_with(map, cell, probability_255);
}

CellSummary CellSummarizer::operator()(const TraversabilityMap& map, const MapCell* cell) {
  return summarize_with(map, cell, [this](float log_odds) {
    if (log_odds != last_log_odds_) {
      last_log_odds_ = log_odds;
      last_p_non_traversable_255_ = probability_255(log_odds);
    }
    return last_p_non_traversable_255_;
  });
}

void summarize_window(const TraversabilityMap& map, std::int32_t min_ix, std::int32_t min_iy, int width_cells,
                      std::span<CellSummary> out) {
  const int rows = width_cells <= 0 ? 0 : static_cast<int>(out.size() / static_cast<std::size_t>(width_cells));
  CellSummarizer summarize;
  for_each_window_cell(map, min_ix, min_iy, width_cells, rows,
                       [&](std::size_t k, const MapCell* cell) { out[k] = summarize(map, cell); });
}

}  // namespace travd
