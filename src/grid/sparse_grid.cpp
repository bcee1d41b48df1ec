#include "grid/sparse_grid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/cpu_features.hpp"
#include "grid/cell_keys.hpp"

// Pass 1 of a build (the points into their cells) is in sparse_grid_accumulate.cpp.

namespace travd {
namespace {

namespace gd = grid_detail;
static_assert(kMaxCellIndex == gd::kIndexBias - 1);

}  // namespace

SparseGrid::SparseGrid(const GridConfig& config, GridPath path)
    : cell_m_(config.cell_m),
      inv_cell_(static_cast<float>(1.0 / config.cell_m)),
      skip_min_rows_(config.skip_odd_rows_min_rows_per_cell),
      simd_(path == GridPath::kSimd && cpu_has_avx2_fma()) {
  if (!(config.cell_m > 0.0) || !std::isfinite(config.cell_m)) {
    throw std::invalid_argument("grid cell_m must be a positive number");
  }
  if (config.skip_odd_rows_min_rows_per_cell < 0) {
    throw std::invalid_argument("grid skip_odd_rows_min_rows_per_cell must be >= 0");
  }
  resize_table(std::size_t{1} << 14);
}

void SparseGrid::resize_table(std::size_t slots) {
  slot_bits_ = std::countr_zero(slots);
  slot_key_.assign(slots, 0);
  slot_cell_.assign(slots, 0);
}

void SparseGrid::reserve(std::size_t max_points, std::size_t max_columns) {
  // A frame has far fewer cells than points; a quarter of the points is a
  // generous bound for a depth image, and the table grows if ever exceeded.
  // generous bound for a depth image (a 640x480 frame makes about 8000), and
  // the table grows if ever exceeded. A small table stays in cache.
  const std::size_t max_cells = std::clamp<std::size_t>(max_points / 16, 1024, 32768);
  std::size_t slots = std::size_t{1} << 14;
  while (slots < 2 * max_cells) slots <<= 1;
  if (slots > slot_key_.size()) resize_table(slots);
  accumulators_.reserve(max_cells);
  cell_order_.reserve(max_cells);
  cells_.reserve(max_cells);
  columns_.reserve(std::min(max_cells, max_columns));
  if (box_column_.size() < max_columns) box_column_.resize(max_columns);
  if (box_count_.size() < max_columns + 1) box_count_.resize(max_columns + 1);
}

std::int64_t SparseGrid::find_column(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t bx = static_cast<std::int64_t>(ix) - box_min_ix_;
  const std::int64_t by = static_cast<std::int64_t>(iy) - box_min_iy_;
  if (bx < 0 || by < 0 || bx >= box_width_ || by >= box_height_) return -1;
  return box_column_[static_cast<std::size_t>(by * box_width_ + bx)];
}

std::uint32_t SparseGrid::find_or_add_cell(std::uint64_t key, std::int32_t ix, std::int32_t iy, std::int32_t iz) {
  const std::uint64_t stored = key + 1;
  const std::size_t mask = slot_key_.size() - 1;
  std::size_t s = slot_of(key);
  for (;; s = (s + 1) & mask) {
    if (slot_key_[s] == stored) return slot_cell_[s];
    if (slot_key_[s] == 0) break;
  }
  if (2 * (accumulators_.size() + 1) > slot_key_.size()) {
    // Keep the table at most half full; growing reallocates (first frames only).
    std::vector<std::uint64_t> keys;
    keys.reserve(accumulators_.size());
    for (const Accumulator& a : accumulators_) keys.push_back(gd::pack_cell_key(a.ix, a.iy, a.iz));
    resize_table(slot_key_.size() * 2);
    for (std::size_t c = 0; c < keys.size(); ++c) {
      const std::size_t m = slot_key_.size() - 1;
      std::size_t t = slot_of(keys[c]);
      while (slot_key_[t] != 0) t = (t + 1) & m;
      slot_key_[t] = keys[c] + 1;
      slot_cell_[t] = static_cast<std::uint32_t>(c);
    }
    return find_or_add_cell(key, ix, iy, iz);
  }
  slot_key_[s] = stored;
  slot_cell_[s] = static_cast<std::uint32_t>(accumulators_.size());
  accumulators_.push_back(Accumulator{{0.0f, 0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f, 0.0f}, 0, 0, ix, iy, iz});
  return slot_cell_[s];
}

void SparseGrid::build(std::span<const Eigen::Vector3f> points_cam, std::span<const Eigen::Vector3f> normals_cam,
                       const CameraToMap& camera_to_map, const GridImage& image) {
  build_impl<true>(points_cam, normals_cam, camera_to_map.rotation().cast<float>(),
                   camera_to_map.translation().cast<float>(), image);
}

void SparseGrid::build_map_frame(std::span<const Eigen::Vector3f> points_map,
                                 std::span<const Eigen::Vector3f> normals_map) {
  build_impl<false>(points_map, normals_map, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero(), GridImage{});
}

template <bool kTransform>
void SparseGrid::build_impl(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                            const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation,
                            const GridImage& image) {
  if (points.size() != normals.size()) throw std::invalid_argument("grid: points and normals differ in size");
  columns_.clear();
  cells_.clear();
  // Empty the table by clearing just the slots of last frame's cells (far
  // fewer than the slots). Each probe finds its key: zeros left by earlier
  // removals are stepped over, never taken for the end of a chain.
  {
    const std::size_t mask = slot_key_.size() - 1;
    for (const Accumulator& a : accumulators_) {
      const std::uint64_t key = gd::pack_cell_key(a.ix, a.iy, a.iz);
      std::size_t s = slot_of(key);
      while (slot_key_[s] != key + 1) s = (s + 1) & mask;
      slot_key_[s] = 0;
    }
    accumulators_.clear();
  }

  accumulate(points, normals, rotation, translation, kTransform, image);
  const std::int32_t min_ix = min_ix_, max_ix = max_ix_, min_iy = min_iy_, max_iy = max_iy_;
  const std::size_t n_cells = accumulators_.size();
  if (n_cells == 0) {
    box_width_ = box_height_ = 0;
    return;
  }
  const std::int64_t width = static_cast<std::int64_t>(max_ix) - min_ix + 1;
  const std::int64_t height = static_cast<std::int64_t>(max_iy) - min_iy + 1;
  // The dense box is the column index; a frame spanning more than this is not
  // a depth camera frame (points beyond the sensor range are rejected upstream).
  constexpr std::int64_t kMaxBoxColumns = std::int64_t{1} << 26;
  if (width * height > kMaxBoxColumns) throw std::invalid_argument("grid: frame extent too large for the column index");
  box_min_ix_ = min_ix;
  box_min_iy_ = min_iy;
  box_width_ = static_cast<std::int32_t>(width);
  box_height_ = static_cast<std::int32_t>(height);
  const auto box_size = static_cast<std::size_t>(width * height);
  if (box_column_.size() < box_size) box_column_.resize(box_size);
  if (box_count_.size() < box_size + 1) box_count_.resize(box_size + 1);

  // Pass 2: counting sort of the cells by column, then by z inside a column
  // (a handful of cells each: insertion sort).
  auto column_of = [&](const Accumulator& a) {
    return static_cast<std::size_t>(a.iy - min_iy) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(a.ix - min_ix);
  };
  std::fill_n(box_count_.begin(), box_size + 1, 0u);
  for (const Accumulator& a : accumulators_) ++box_count_[column_of(a) + 1];
  for (std::size_t c = 1; c <= box_size; ++c) box_count_[c] += box_count_[c - 1];
  cell_order_.resize(n_cells);
  for (std::size_t k = 0; k < n_cells; ++k) cell_order_[box_count_[column_of(accumulators_[k])]++] = static_cast<std::uint32_t>(k);

  // Pass 3: emit columns (in box order) and their cells (in z order).
  std::fill_n(box_column_.begin(), box_size, -1);
  std::size_t k = 0;
  while (k < n_cells) {
    const std::size_t box = column_of(accumulators_[cell_order_[k]]);
    std::size_t end = k + 1;
    while (end < n_cells && column_of(accumulators_[cell_order_[end]]) == box) ++end;
    for (std::size_t a = k + 1; a < end; ++a) {
      const std::uint32_t v = cell_order_[a];
      std::size_t b = a;
      while (b > k && accumulators_[cell_order_[b - 1]].iz > accumulators_[v].iz) {
        cell_order_[b] = cell_order_[b - 1];
        --b;
      }
      cell_order_[b] = v;
    }
    GridColumn column;
    column.ix = accumulators_[cell_order_[k]].ix;
    column.iy = accumulators_[cell_order_[k]].iy;
    column.first_cell = static_cast<std::uint32_t>(cells_.size());
    column.cell_count = static_cast<std::uint32_t>(end - k);
    for (; k < end; ++k) {
      const Accumulator& a = accumulators_[cell_order_[k]];
      GridCell cell;
      cell.iz = a.iz;
      cell.point_count = a.points;
      cell.mean_point_m = Eigen::Map<const Eigen::Vector3f>(a.point_sum) / static_cast<float>(a.points);
      Eigen::Vector3f normal_sum = Eigen::Map<const Eigen::Vector3f>(a.normal_sum);
      if constexpr (kTransform) {
        cell.mean_point_m = rotation * cell.mean_point_m + translation;
        normal_sum = rotation * normal_sum;
      }
      const float norm = normal_sum.norm();
      // Normals that cancel out (opposite orientations) carry no direction.
      if (a.normals > 0 && norm > 1e-3f * static_cast<float>(a.normals)) {
        cell.mean_normal = normal_sum / norm;
        cell.normal_count = a.normals;
      }
      cells_.push_back(cell);
    }
    box_column_[box] = static_cast<std::int32_t>(columns_.size());
    columns_.push_back(column);
  }
}

template void SparseGrid::build_impl<true>(std::span<const Eigen::Vector3f>, std::span<const Eigen::Vector3f>,
                                           const Eigen::Matrix3f&, const Eigen::Vector3f&, const GridImage&);
template void SparseGrid::build_impl<false>(std::span<const Eigen::Vector3f>, std::span<const Eigen::Vector3f>,
                                            const Eigen::Matrix3f&, const Eigen::Vector3f&, const GridImage&);

}  // namespace travd
