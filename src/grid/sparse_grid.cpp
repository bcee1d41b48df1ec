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
// The fewest hash slots a frame uses.
constexpr std::size_t kMinSlots = std::size_t{1} << 12;

}  // namespace

SparseGrid::SparseGrid(const GridConfig& config, GridPath path)
    : cell_m_(config.cell_m),
      inv_cell_(static_cast<float>(1.0 / config.cell_m)),
      skip_min_rows_(config.skip_odd_rows_min_rows_per_cell),
      path_(path != GridPath::kScalar && cpu_has_avx2_fma() ? path : GridPath::kScalar),
      avx512vl_(path_ == GridPath::kSimd && cpu_has_avx512vl()) {
  if (!(config.cell_m > 0.0) || !std::isfinite(config.cell_m)) {
    throw std::invalid_argument("grid cell_m must be a positive number");
  }
  if (config.skip_odd_rows_min_rows_per_cell < 0) {
    throw std::invalid_argument("grid skip_odd_rows_min_rows_per_cell must be >= 0");
  }
  use_slots(kMinSlots);
}

// The first `slots` (a power of two) slots, emptied; the table grows to hold
// them if it must (reserve() sizes it, so only a frame beyond that allocates).
void SparseGrid::use_slots(std::size_t slots) {
  if (slots > slot_cell_.size()) slot_cell_.resize(slots);
  slot_bits_ = std::countr_zero(slots);
  std::fill_n(slot_cell_.begin(), slots, 0u);
}

void SparseGrid::reserve(std::size_t max_points, std::size_t max_columns) {
  // A frame has far fewer cells than points; a sixteenth of the points is a
  // generous bound for a depth image (a 640x480 frame makes about 8000), and
  // the table grows if ever exceeded.
  const std::size_t max_cells = std::clamp<std::size_t>(max_points / 16, 1024, 32768);
  if (slot_cell_.size() < 2 * max_cells) slot_cell_.resize(std::bit_ceil(2 * max_cells));
  accumulators_.reserve(max_cells);
  cell_order_.reserve(max_cells);
  cells_.reserve(max_cells);
  columns_.reserve(std::min(max_cells, max_columns));
  if (box_column_.size() < max_columns) box_column_.resize(max_columns);
  if (box_count_.size() < max_columns + 1) box_count_.resize(max_columns + 1);
}

std::uint32_t SparseGrid::find_or_add_cell(std::uint64_t key) {
  const std::size_t mask = (std::size_t{1} << slot_bits_) - 1;
  std::size_t s = slot_of(key);
  for (;; s = (s + 1) & mask) {
    const std::uint32_t c = slot_cell_[s];
    if (c == 0) break;
    if (accumulators_[c - 1].key == key) return c - 1;
  }
  if (2 * (accumulators_.size() + 1) > mask + 1) {
    // Keep the slots in use at most half full: twice as many, and every cell
    // entered again (a frame with more cells than the last one's by far).
    use_slots(2 * (mask + 1));
    const std::size_t m = (std::size_t{1} << slot_bits_) - 1;
    for (std::size_t c = 0; c < accumulators_.size(); ++c) {
      std::size_t t = slot_of(accumulators_[c].key);
      while (slot_cell_[t] != 0) t = (t + 1) & m;
      slot_cell_[t] = static_cast<std::uint32_t>(c + 1);
    }
    return find_or_add_cell(key);
  }
  // A new cell: the bounding box of the columns grows to hold it.
  const std::int32_t ix = gd::unpack_cell_index(key, 2), iy = gd::unpack_cell_index(key, 1);
  min_ix_ = std::min(min_ix_, ix);
  max_ix_ = std::max(max_ix_, ix);
  min_iy_ = std::min(min_iy_, iy);
  max_iy_ = std::max(max_iy_, iy);
  accumulators_.push_back(Accumulator{{0.0f, 0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f, 0.0f}, key, 0, 0});
  slot_cell_[s] = static_cast<std::uint32_t>(accumulators_.size());
  return static_cast<std::uint32_t>(accumulators_.size() - 1);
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
  // Slots for 4x the last frame's cells (consecutive frames hold about as
  // many), emptied: a small table stays in cache. A frame with more cells
  // doubles it as it goes (find_or_add_cell).
  use_slots(std::clamp<std::size_t>(std::bit_ceil(4 * accumulators_.size() + 1), kMinSlots, slot_cell_.size()));
  accumulators_.clear();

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
    return static_cast<std::size_t>(gd::unpack_cell_index(a.key, 1) - min_iy) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(gd::unpack_cell_index(a.key, 2) - min_ix);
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
      // One column: the keys differ in iz alone, and order as it does.
      while (b > k && accumulators_[cell_order_[b - 1]].key > accumulators_[v].key) {
        cell_order_[b] = cell_order_[b - 1];
        --b;
      }
      cell_order_[b] = v;
    }
    GridColumn column;
    column.ix = gd::unpack_cell_index(accumulators_[cell_order_[k]].key, 2);
    column.iy = gd::unpack_cell_index(accumulators_[cell_order_[k]].key, 1);
    column.first_cell = static_cast<std::uint32_t>(cells_.size());
    column.cell_count = static_cast<std::uint32_t>(end - k);
    for (; k < end; ++k) {
      const Accumulator& a = accumulators_[cell_order_[k]];
      GridCell cell;
      cell.iz = gd::unpack_cell_index(a.key, 0);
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
