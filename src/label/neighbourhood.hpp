// Column neighbourhoods of the labeller's rules, and the one iterator over them.
//
// Purpose: the step rule, its application across drop edges, the
// truncated-column rule (all within step_radius_m in x-y) and the slope
// filter's cross (arm slope_filter_arm_cells) each look at the columns around
// one column. The shapes are offset lists built once per Labeller;
// for_each_column_slot_at() is the single loop that visits them (and
// for_each_column_at() that loop skipping absent columns), so every rule
// visits its neighbourhood the same way, in the same order.
//
// Contract (pure, header-only, no allocation in the iterator):
//  - disc_offsets(r): every (dx, dy) with dx^2 + dy^2 <= r^2 (the centre
//    included), r in cells, rows dy ascending, dx ascending within a row; a
//    1e-9 slack keeps a neighbour at exactly r whatever the rounding of r.
//    r <= 127 (offsets are int8; the config allows 16).
//  - cross_offsets(arm): (d,0), (-d,0), (0,d), (0,-d) for d = 1..arm, the
//    centre excluded (the opening treats the centre itself); arm <= 127.
//  - for_each_column_at(grid, ix, iy, offsets, visit) calls visit(k) for each
//    offset in order whose column (ix + dx, iy + dy) the grid holds, k its
//    index into grid.columns(). Rules filter further (e.g. observed columns).
//  - for_each_column_slot_at(grid, ix, iy, offsets, absent, visit) calls
//    visit(k) for every offset in order, k = absent where the grid holds no
//    column: for a rule whose per-column arrays hold a neutral entry at index
//    absent, so that its loop does not branch on whether each neighbour
//    exists (which a real frame's ragged footprint makes unpredictable).
//    for_each_column_at() is this loop, skipping absent.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grid/sparse_grid.hpp"

namespace travd {

struct ColumnOffset {
  std::int8_t dx = 0;
  std::int8_t dy = 0;
};

[[nodiscard]] inline std::vector<ColumnOffset> disc_offsets(double radius_cells) {
  const int reach = static_cast<int>(std::floor(radius_cells + 1e-9));
  const double r2 = radius_cells * radius_cells + 1e-9;
  std::vector<ColumnOffset> offsets;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      if (dx * dx + dy * dy <= r2) offsets.push_back({static_cast<std::int8_t>(dx), static_cast<std::int8_t>(dy)});
    }
  }
  return offsets;
}

[[nodiscard]] inline std::vector<ColumnOffset> cross_offsets(int arm) {
  std::vector<ColumnOffset> offsets;
  for (int d = 1; d <= arm; ++d) {
    const auto s = static_cast<std::int8_t>(d);
    const auto minus_s = static_cast<std::int8_t>(-d);
    offsets.insert(offsets.end(), {{s, 0}, {minus_s, 0}, {0, s}, {0, minus_s}});
  }
  return offsets;
}

template <typename Visit>
inline void for_each_column_slot_at(const SparseGrid& grid, std::int32_t ix, std::int32_t iy,
                                    std::span<const ColumnOffset> offsets, std::size_t absent, Visit&& visit) {
  for (const ColumnOffset& offset : offsets) {
    const std::int64_t other = grid.find_column(ix + offset.dx, iy + offset.dy);
    visit(other >= 0 ? static_cast<std::size_t>(other) : absent);
  }
}

template <typename Visit>
inline void for_each_column_at(const SparseGrid& grid, std::int32_t ix, std::int32_t iy,
                               std::span<const ColumnOffset> offsets, Visit&& visit) {
  constexpr std::size_t kAbsent = SIZE_MAX;
  for_each_column_slot_at(grid, ix, iy, offsets, kAbsent, [&](std::size_t k) {
    if (k != kAbsent) visit(k);
  });
}

}  // namespace travd
