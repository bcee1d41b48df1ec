// TraversabilityMap's height rules (see traversability_map.hpp): the step
// rule on the fused heights, over the cells a frame touched and their
// neighbourhood only.
//
// Why a dense scratch: the rule looks at every cell within step_radius_m of
// every cell it updates; copying the fused heights of the frame's box (plus
// twice the radius) into a flat array once per frame makes each of those
// looks an array read instead of a tile lookup. The box is the frame's
// footprint, which reserve_frame() sizes the scratch for.
#include <algorithm>
#include <cmath>
#include <limits>

#include "fuse/traversability_map.hpp"

namespace travd {
namespace {

constexpr float kNoHeight = std::numeric_limits<float>::quiet_NaN();

// [lo, hi] dilated by d, kept inside the int32 range.
std::int32_t dilate_low(std::int32_t lo, int d) {
  return static_cast<std::int32_t>(std::max<std::int64_t>(std::int64_t{lo} - d, std::numeric_limits<std::int32_t>::min()));
}
std::int32_t dilate_high(std::int32_t hi, int d) {
  return static_cast<std::int32_t>(std::min<std::int64_t>(std::int64_t{hi} + d, std::numeric_limits<std::int32_t>::max()));
}

}  // namespace

void TraversabilityMap::reserve_frame(std::size_t max_columns) {
  const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(max_columns)))) +
                    4 * static_cast<std::size_t>(reach_cells_) + 1;
  heights_.reserve(side * side);
  decided_.reserve(side * side);
  row_lo_.reserve(side);
  row_hi_.reserve(side);
  row_gaps_.reserve(side);
}

MapCell* TraversabilityMap::cell_at(std::int32_t ix, std::int32_t iy, std::int64_t& cached_tile) {
  const std::int32_t tx = ix >> kTileShift, ty = iy >> kTileShift;
  if (cached_tile < 0 || tiles_[static_cast<std::size_t>(cached_tile)].tx != tx ||
      tiles_[static_cast<std::size_t>(cached_tile)].ty != ty) {
    cached_tile = find_tile(tx, ty);
    if (cached_tile < 0) return nullptr;
  }
  return &tiles_[static_cast<std::size_t>(cached_tile)]
              .cells[((iy & (kTileCells - 1)) << kTileShift) | (ix & (kTileCells - 1))];
}

void TraversabilityMap::apply_height_rules(const MapBounds& box) {
  const int reach = reach_cells_;
  scratch_box_ = MapBounds{dilate_low(box.min_ix, 2 * reach), dilate_low(box.min_iy, 2 * reach),
                           dilate_high(box.max_ix, 2 * reach), dilate_high(box.max_iy, 2 * reach)};
  const std::int64_t width = std::int64_t{scratch_box_.max_ix} - scratch_box_.min_ix + 1;
  const std::int64_t height = std::int64_t{scratch_box_.max_iy} - scratch_box_.min_iy + 1;
  heights_.resize(static_cast<std::size_t>(width * height));
  decided_.assign(heights_.size(), 0);

  // Fused heights of the scratch box.
  std::int64_t tile = -1;
  for (std::int64_t r = 0; r < height; ++r) {
    const auto iy = static_cast<std::int32_t>(scratch_box_.min_iy + r);
    for (std::int64_t c = 0; c < width; ++c) {
      const MapCell* cell = cell_at(static_cast<std::int32_t>(scratch_box_.min_ix + c), iy, tile);
      heights_[static_cast<std::size_t>(r * width + c)] =
          cell != nullptr && cell->height_samples > 0 ? cell->height_m : kNoHeight;
    }
  }

  // The step rule for every cell within reach of the frame's box: all of
  // their neighbours lie inside the scratch box. A row at a time, one disc
  // offset at a time over the whole row: contiguous reads without a branch,
  // which the compiler vectorises. A neighbour without a height is NaN, which
  // std::min / std::max with the running value first ignore (and a centre
  // without one is skipped below); min and max do not depend on the order.
  const auto inner = static_cast<std::size_t>(width - 2 * reach);
  row_lo_.resize(inner);
  row_hi_.resize(inner);
  row_gaps_.resize(inner);
  float* lo = row_lo_.data();
  float* hi = row_hi_.data();
  std::uint32_t* gaps = row_gaps_.data();
  for (std::int64_t r = reach; r < height - reach; ++r) {
    const float* centre_row = heights_.data() + r * width + reach;
    for (std::size_t k = 0; k < inner; ++k) {
      lo[k] = hi[k] = centre_row[k];
      gaps[k] = 0;
    }
    for (const ColumnOffset& o : step_disc_) {
      const float* n = centre_row + o.dy * width + o.dx;
      for (std::size_t k = 0; k < inner; ++k) {
        lo[k] = std::min(lo[k], n[k]);
        hi[k] = std::max(hi[k], n[k]);
        gaps[k] |= static_cast<std::uint32_t>(n[k] != n[k]);
      }
    }
    const auto iy = static_cast<std::int32_t>(scratch_box_.min_iy + r);
    for (std::size_t k = 0; k < inner; ++k) {
      const float h = centre_row[k];
      if (std::isnan(h)) continue;
      const bool step = hi[k] - h > max_step_m_ || h - lo[k] > max_step_m_;
      const auto c = static_cast<std::int64_t>(k) + reach;
      MapCell* cell = cell_at(static_cast<std::int32_t>(scratch_box_.min_ix + c), iy, tile);
      cell->flags = static_cast<std::uint8_t>(step ? (cell->flags | kCellFusedStep) : (cell->flags & ~kCellFusedStep));
      decided_[static_cast<std::size_t>(r * width + c)] = gaps[k] == 0 && !step ? 1 : 0;
    }
  }
}

bool TraversabilityMap::neighbourhood_decided(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t c = std::int64_t{ix} - scratch_box_.min_ix;
  const std::int64_t r = std::int64_t{iy} - scratch_box_.min_iy;
  const std::int64_t width = std::int64_t{scratch_box_.max_ix} - scratch_box_.min_ix + 1;
  return decided_[static_cast<std::size_t>(r * width + c)] != 0;
}

}  // namespace travd
