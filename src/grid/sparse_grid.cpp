#include "grid/sparse_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace travd {
namespace {

// Grows a buffer to at least n elements. Only the first frame (or a frame
// larger than any before) pays for it; steady state reuses the storage.
template <typename T>
void ensure_size(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

}  // namespace

SparseGrid::SparseGrid(const GridConfig& config)
    : cell_m_(config.cell_m), inv_cell_(static_cast<float>(1.0 / config.cell_m)) {
  if (!(config.cell_m > 0.0) || !std::isfinite(config.cell_m)) {
    throw std::invalid_argument("grid cell_m must be a positive number");
  }
}

void SparseGrid::reserve(std::size_t max_points, std::size_t max_columns) {
  for (auto* v : {&point_ix_, &point_iy_, &point_iz_}) ensure_size(*v, max_points);
  ensure_size(point_order_, max_points);
  ensure_size(scratch_order_, max_points);
  ensure_size(point_map_, max_points);
  ensure_size(normal_map_, max_points);
  ensure_size(box_column_, max_columns);
  ensure_size(box_count_, max_columns + 1);
  columns_.reserve(max_columns);
  cells_.reserve(max_points);
}

std::int32_t SparseGrid::cell_index(double coordinate_m) const {
  return static_cast<std::int32_t>(std::floor(coordinate_m / cell_m_));
}

std::int64_t SparseGrid::find_column(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t bx = static_cast<std::int64_t>(ix) - box_min_ix_;
  const std::int64_t by = static_cast<std::int64_t>(iy) - box_min_iy_;
  if (bx < 0 || by < 0 || bx >= box_width_ || by >= box_height_) return -1;
  return box_column_[static_cast<std::size_t>(by * box_width_ + bx)];
}

void SparseGrid::build(std::span<const Eigen::Vector3f> points_cam, std::span<const Eigen::Vector3f> normals_cam,
                       const CameraToMap& camera_to_map) {
  build_impl<true>(points_cam, normals_cam, camera_to_map.rotation().cast<float>(),
                   camera_to_map.translation().cast<float>());
}

void SparseGrid::build_map_frame(std::span<const Eigen::Vector3f> points_map,
                                 std::span<const Eigen::Vector3f> normals_map) {
  build_impl<false>(points_map, normals_map, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero());
}

template <bool kTransform>
void SparseGrid::build_impl(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                            const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation) {
  if (points.size() != normals.size()) throw std::invalid_argument("grid: points and normals differ in size");
  columns_.clear();
  cells_.clear();
  const std::size_t n_in = points.size();
  ensure_size(point_ix_, n_in);
  ensure_size(point_iy_, n_in);
  ensure_size(point_iz_, n_in);
  ensure_size(point_map_, n_in);
  ensure_size(normal_map_, n_in);
  ensure_size(point_order_, n_in);
  ensure_size(scratch_order_, n_in);

  // Pass 1: move valid points into the map frame, discretise, and find the
  // frame's bounding box of column and z indices.
  std::int32_t min_ix = std::numeric_limits<std::int32_t>::max(), max_ix = std::numeric_limits<std::int32_t>::min();
  std::int32_t min_iy = min_ix, max_iy = max_ix, min_iz = min_ix, max_iz = max_ix;
  std::size_t n = 0;
  // Coordinates whose cell index would overflow int32 are refused (garbage in).
  constexpr float kMaxIndex = 1.0e9f;
  for (std::size_t i = 0; i < n_in; ++i) {
    const Eigen::Vector3f& p_in = points[i];
    if (!p_in.allFinite()) continue;
    Eigen::Vector3f p = p_in;
    Eigen::Vector3f nrm = normals[i];
    if constexpr (kTransform) {
      p = rotation * p_in + translation;
      nrm = rotation * normals[i];
    }
    const float fx = std::floor(p.x() * inv_cell_), fy = std::floor(p.y() * inv_cell_),
                fz = std::floor(p.z() * inv_cell_);
    if (!(std::fabs(fx) < kMaxIndex && std::fabs(fy) < kMaxIndex && std::fabs(fz) < kMaxIndex)) continue;
    const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy),
               iz = static_cast<std::int32_t>(fz);
    point_ix_[n] = ix;
    point_iy_[n] = iy;
    point_iz_[n] = iz;
    point_map_[n] = p;
    normal_map_[n] = nrm;
    min_ix = std::min(min_ix, ix);
    max_ix = std::max(max_ix, ix);
    min_iy = std::min(min_iy, iy);
    max_iy = std::max(max_iy, iy);
    min_iz = std::min(min_iz, iz);
    max_iz = std::max(max_iz, iz);
    ++n;
  }
  if (n == 0) {
    box_width_ = box_height_ = 0;
    return;
  }
  const std::int64_t width = static_cast<std::int64_t>(max_ix) - min_ix + 1;
  const std::int64_t height = static_cast<std::int64_t>(max_iy) - min_iy + 1;
  const std::int64_t depth = static_cast<std::int64_t>(max_iz) - min_iz + 1;
  // The dense box is the column hash; a frame spanning more than this is not a
  // depth camera frame (points beyond the sensor range are rejected upstream).
  constexpr std::int64_t kMaxBoxColumns = std::int64_t{1} << 26;
  if (width * height > kMaxBoxColumns || depth > kMaxBoxColumns) {
    throw std::invalid_argument("grid: frame extent too large for the column index");
  }
  box_min_ix_ = min_ix;
  box_min_iy_ = min_iy;
  box_width_ = static_cast<std::int32_t>(width);
  box_height_ = static_cast<std::int32_t>(height);
  const auto box_size = static_cast<std::size_t>(width * height);
  const auto z_size = static_cast<std::size_t>(depth);
  ensure_size(box_column_, box_size);
  ensure_size(box_count_, std::max(box_size, z_size) + 1);

  // Pass 2: LSD radix sort of the points by (column, z) as two stable counting
  // sorts: first by z, then by column. Each is O(n); together they leave the
  // points grouped by column, and each column's points ordered by z.
  std::fill_n(box_count_.begin(), z_size + 1, 0u);
  for (std::size_t i = 0; i < n; ++i) ++box_count_[static_cast<std::size_t>(point_iz_[i] - min_iz) + 1];
  for (std::size_t z = 1; z <= z_size; ++z) box_count_[z] += box_count_[z - 1];
  for (std::size_t i = 0; i < n; ++i) {
    scratch_order_[box_count_[static_cast<std::size_t>(point_iz_[i] - min_iz)]++] = static_cast<std::uint32_t>(i);
  }
  auto column_of = [&](std::uint32_t i) {
    return static_cast<std::size_t>(point_iy_[i] - min_iy) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(point_ix_[i] - min_ix);
  };
  std::fill_n(box_count_.begin(), box_size + 1, 0u);
  for (std::size_t i = 0; i < n; ++i) ++box_count_[column_of(static_cast<std::uint32_t>(i)) + 1];
  for (std::size_t c = 1; c <= box_size; ++c) box_count_[c] += box_count_[c - 1];
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = scratch_order_[k];
    point_order_[box_count_[column_of(i)]++] = i;
  }

  // Pass 3: run-length aggregation into cells and columns.
  std::fill_n(box_column_.begin(), box_size, -1);
  std::size_t k = 0;
  while (k < n) {
    const std::uint32_t first = point_order_[k];
    const std::size_t box = column_of(first);
    GridColumn column;
    column.ix = point_ix_[first];
    column.iy = point_iy_[first];
    column.first_cell = static_cast<std::uint32_t>(cells_.size());
    while (k < n && column_of(point_order_[k]) == box) {
      const std::int32_t iz = point_iz_[point_order_[k]];
      Eigen::Vector3f point_sum = Eigen::Vector3f::Zero();
      Eigen::Vector3f normal_sum = Eigen::Vector3f::Zero();
      std::uint32_t points_in = 0, normals_in = 0;
      while (k < n) {
        const std::uint32_t i = point_order_[k];
        if (point_iz_[i] != iz || column_of(i) != box) break;
        point_sum += point_map_[i];
        ++points_in;
        if (normal_map_[i].allFinite()) {
          normal_sum += normal_map_[i];
          ++normals_in;
        }
        ++k;
      }
      GridCell cell;
      cell.iz = iz;
      cell.point_count = points_in;
      cell.mean_point_m = point_sum / static_cast<float>(points_in);
      const float norm = normal_sum.norm();
      // Normals that cancel out (opposite orientations) carry no direction.
      if (normals_in > 0 && norm > 1e-3f * static_cast<float>(normals_in)) {
        cell.mean_normal = normal_sum / norm;
        cell.normal_count = normals_in;
      }
      cells_.push_back(cell);
    }
    column.cell_count = static_cast<std::uint32_t>(cells_.size()) - column.first_cell;
    box_column_[box] = static_cast<std::int32_t>(columns_.size());
    columns_.push_back(column);
  }
}

template void SparseGrid::build_impl<true>(std::span<const Eigen::Vector3f>, std::span<const Eigen::Vector3f>,
                                           const Eigen::Matrix3f&, const Eigen::Vector3f&);
template void SparseGrid::build_impl<false>(std::span<const Eigen::Vector3f>, std::span<const Eigen::Vector3f>,
                                            const Eigen::Matrix3f&, const Eigen::Vector3f&);

}  // namespace travd
