// Scoring an estimated traversability raster against a ground-truth raster.
//
// Purpose: the paper's evaluation numbers (share of wrong and of unknown
// cells) computed the same way for every run.
//
// Contract: the evaluated region is the truth's cells that are known
// (kMapNonTraversable or kMapTraversable). Each is compared with the estimate
// cell at the same WORLD position: the two rasters may have different sizes and
// origins, provided they share the resolution (within 1e-9 m) and their
// origins differ by whole cells (within 1e-6 of a cell); otherwise
// std::invalid_argument. An evaluated cell outside the estimate, or kMapUnknown
// in it, counts as unknown; a known estimate that differs from the truth counts
// as wrong, and additionally as false_traversable (truth non-traversable,
// estimate traversable: the dangerous error) or false_non_traversable.
// Percentages are of cells_evaluated, and 0 when nothing was evaluated (check
// cells_evaluated before trusting them) -- except
// false_traversable_of_obstacles_pct, the share of the truly non-traversable
// cells the estimate calls traversable (how often an obstacle is called safe:
// what a motion controller cares about), 0 when the truth has none.
#pragma once

#include <cstddef>
#include <string>

#include "io/map_files.hpp"

namespace travd {

struct MapScore {
  std::size_t cells_evaluated = 0;
  std::size_t truth_non_traversable = 0;  // evaluated cells that are non-traversable in truth
  std::size_t wrong = 0;
  std::size_t unknown = 0;
  std::size_t false_traversable = 0;
  std::size_t false_non_traversable = 0;

  [[nodiscard]] double wrong_pct() const { return percent(wrong); }
  [[nodiscard]] double unknown_pct() const { return percent(unknown); }
  [[nodiscard]] double false_traversable_pct() const { return percent(false_traversable); }
  [[nodiscard]] double false_non_traversable_pct() const { return percent(false_non_traversable); }
  [[nodiscard]] double false_traversable_of_obstacles_pct() const {
    return truth_non_traversable == 0 ? 0.0
                                      : 100.0 * static_cast<double>(false_traversable) /
                                            static_cast<double>(truth_non_traversable);
  }

 private:
  [[nodiscard]] double percent(std::size_t count) const {
    return cells_evaluated == 0 ? 0.0
                                : 100.0 * static_cast<double>(count) / static_cast<double>(cells_evaluated);
  }
};

MapScore score_map(const MapRaster& estimate, const MapRaster& truth);

// One line, e.g. "evaluated 1200 cells (300 non-traversable): wrong 2.50% (30),
// unknown 1.00% (12), false traversable 0.25% of all cells (3), false
// traversable of obstacles 1.00% (3 of 300), false non-traversable 2.25% (27)".
std::string format_score(const MapScore& score);

}  // namespace travd
