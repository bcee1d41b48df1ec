#include "io/map_score.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

namespace travd {
namespace {

void check_shape(const MapRaster& raster, const char* which) {
  const bool sized = raster.width_px >= 0 && raster.height_px >= 0 &&
                     raster.cells.size() == static_cast<std::size_t>(raster.width_px) *
                                                static_cast<std::size_t>(raster.height_px);
  if (!sized || !std::isfinite(raster.origin_x_m) || !std::isfinite(raster.origin_y_m) ||
      !std::isfinite(raster.resolution_m) || raster.resolution_m <= 0.0) {
    throw std::invalid_argument(std::string("score_map: the ") + which +
                                " raster is malformed (size, resolution or origin)");
  }
}

// Whole-cell offset from one origin coordinate to another.
std::int64_t cell_offset(double from_m, double to_m, double resolution_m, const char* axis) {
  const double cells = (to_m - from_m) / resolution_m;
  const double rounded = std::round(cells);
  if (std::abs(cells - rounded) > 1e-6 || std::abs(rounded) > 1e9) {
    char message[200];
    std::snprintf(message, sizeof message,
                  "score_map: origins differ by %.9g cells in %s; they must differ by whole cells", cells, axis);
    throw std::invalid_argument(message);
  }
  return static_cast<std::int64_t>(rounded);
}

}  // namespace

MapScore score_map(const MapRaster& estimate, const MapRaster& truth) {
  check_shape(estimate, "estimate");
  check_shape(truth, "truth");
  if (std::abs(estimate.resolution_m - truth.resolution_m) > 1e-9) {
    char message[200];
    std::snprintf(message, sizeof message,
                  "score_map: resolutions differ (estimate %.9g m, truth %.9g m); resample one of them first",
                  estimate.resolution_m, truth.resolution_m);
    throw std::invalid_argument(message);
  }
  // Truth column c is estimate column c + dx; truth row-from-bottom b is
  // estimate row-from-bottom b + dy.
  const std::int64_t dx = cell_offset(estimate.origin_x_m, truth.origin_x_m, truth.resolution_m, "x");
  const std::int64_t dy = cell_offset(estimate.origin_y_m, truth.origin_y_m, truth.resolution_m, "y");

  MapScore score;
  for (int row = 0; row < truth.height_px; ++row) {
    const std::int64_t estimate_from_bottom = static_cast<std::int64_t>(truth.height_px - 1 - row) + dy;
    const std::int64_t estimate_row = static_cast<std::int64_t>(estimate.height_px) - 1 - estimate_from_bottom;
    const bool row_inside = estimate_row >= 0 && estimate_row < estimate.height_px;
    for (int column = 0; column < truth.width_px; ++column) {
      const std::uint8_t expected = truth.cells[truth.index(column, row)];
      if (expected != kMapTraversable && expected != kMapNonTraversable) continue;
      ++score.cells_evaluated;
      if (expected == kMapNonTraversable) ++score.truth_non_traversable;
      const std::int64_t estimate_column = column + dx;
      if (!row_inside || estimate_column < 0 || estimate_column >= estimate.width_px) {
        ++score.unknown;
        continue;
      }
      const std::uint8_t got =
          estimate.cells[estimate.index(static_cast<int>(estimate_column), static_cast<int>(estimate_row))];
      if (got != kMapTraversable && got != kMapNonTraversable) {
        ++score.unknown;
      } else if (got != expected) {
        ++score.wrong;
        if (got == kMapTraversable) {
          ++score.false_traversable;
        } else {
          ++score.false_non_traversable;
        }
      }
    }
  }
  return score;
}

std::string format_score(const MapScore& score) {
  char line[384];
  std::snprintf(line, sizeof line,
                "evaluated %zu cells (%zu non-traversable): wrong %.2f%% (%zu), unknown %.2f%% (%zu), "
                "false traversable %.2f%% of all cells (%zu), false traversable of obstacles %.2f%% (%zu of %zu), "
                "false non-traversable %.2f%% (%zu)",
                score.cells_evaluated, score.truth_non_traversable, score.wrong_pct(), score.wrong,
                score.unknown_pct(), score.unknown, score.false_traversable_pct(), score.false_traversable,
                score.false_traversable_of_obstacles_pct(), score.false_traversable, score.truth_non_traversable,
                score.false_non_traversable_pct(), score.false_non_traversable);
  return line;
}

}  // namespace travd
