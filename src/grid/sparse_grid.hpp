// Sparse 3D grid of one frame's points (paper III-C).
//
// Purpose: discretise the frame's map-frame points into cubic cells
// (cell_m, 4 cm by default). Cells are grouped into columns by their (x, y)
// index; inside a column they are ordered by z. Each cell keeps the mean point
// and the mean normal of what fell in it.
//
// Implementation (chosen by benchmark against the paper's unordered_map of
// std::map, see bench/bench_grid.cpp): the points' cell keys are computed a
// block at a time (grid/cell_keys.hpp: AVX2, or its AVX-512VL build, when
// the CPU has it, else the scalar reference; identical keys), then the
// points accumulate, in pixel order, straight into cells found through an
// open-addressing hash of (ix, iy, iz); consecutive pixels mostly fall in
// the same cell, so most points skip the hash and add to sums held in
// registers. The few thousand cells are then ordered by (column, z) with a
// counting sort over the frame's dense x-y bounding box, which doubles as an
// O(1) perfect hash from (ix, iy) to the column. Same semantics as the
// paper's structure: instantiate only non-empty cells, access any cell and
// its neighbours, iterate a column's cells in z order.
//
// Contract: no I/O, no clock, no threads. reserve() sizes every buffer; build()
// does not allocate while the frame fits what was reserved (it grows, once, if
// not). Cell index (ix, iy, iz) = floor(coordinate / cell_m), so cell
// boundaries are the same in every frame and in the ground truth.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <span>

#include "core/types.hpp"

namespace travd {

// The cell indices travd represents: |index| <= kMaxCellIndex (2^20 - 1 cells,
// +-42 km at 4 cm; the grid packs three into a 64-bit key). A coordinate
// beyond, or a non-finite one, has no cell: every stage skips it as garbage
// in, so no index arithmetic (neighbour offsets, window placement) overflows.
inline constexpr std::int32_t kMaxCellIndex = (1 << 20) - 1;

// floor(scaled) when representable, else nullopt; scaled = coordinate / cell
// edge, computed by the caller in the precision its stage uses.
[[nodiscard]] inline std::optional<std::int32_t> cell_index_of_scaled(double scaled) {
  const double index = std::floor(scaled);
  if (!(std::fabs(index) <= kMaxCellIndex)) return std::nullopt;  // NaN too
  return static_cast<std::int32_t>(index);
}

struct GridConfig {
  double cell_m = 0.04;
  // The footprint skip: a point on an odd image row is left out when its
  // surface spans at least this many image rows per cell (cell_m f |n.p| /
  // |p|^2, grid/cell_keys.hpp), where the even rows alone still give the cell
  // points. 0 = off. Applies to build() given the image (camera-frame points).
  // 4 (measured, 2026-12-24): grid -10 % on the catacomb drive, the fixed
  // scenes' maps within 2 cells of every row.
  int skip_odd_rows_min_rows_per_cell = 4;
};

// The layout of build()'s points as a depth image: row-major, width_px per
// row (0: not an image, no footprint skip), focal_px the focal length along
// the image's columns (fy) in pixels.
struct GridImage {
  std::size_t width_px = 0;
  double focal_px = 0.0;
};

enum class GridPath : std::uint8_t {
  kScalar,  // reference: cell keys one point at a time
  kSimd,    // cell keys eight points at a time with AVX2 when the CPU has it,
            // else kScalar; the grid is the same bit for bit. On a CPU with
            // AVX-512 F/VL/DQ/BW the same kernel source runs as built for it
            // (32 vector registers, no spills; same bits)
  kAvx2,    // the AVX2 build of that kernel even where AVX-512 is present (for
            // tests and before / after benchmarks); else as kSimd
};

struct GridCell {
  Eigen::Vector3f mean_point_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f mean_normal = Eigen::Vector3f::Zero();  // unit, or zero if no normal fell in
  std::int32_t iz = 0;
  std::uint32_t point_count = 0;
  std::uint32_t normal_count = 0;
};

struct GridColumn {
  std::int32_t ix = 0;
  std::int32_t iy = 0;
  std::uint32_t first_cell = 0;  // index into cells(), cells ordered by iz
  std::uint32_t cell_count = 0;
};

class SparseGrid {
 public:
  explicit SparseGrid(const GridConfig& config = {}, GridPath path = GridPath::kSimd);

  // Sizes buffers for up to max_points points spread over a bounding box of up
  // to max_columns columns.
  void reserve(std::size_t max_points, std::size_t max_columns);

  // Replaces the grid's content with the given points (camera frame, NaN =
  // skip) and normals (camera frame, NaN = no normal) moved into the map frame.
  // Given the image the points come from, the footprint skip (GridConfig)
  // leaves out odd-row points: it is computed on the camera-frame points,
  // whose origin is the camera.
  void build(std::span<const Eigen::Vector3f> points_cam, std::span<const Eigen::Vector3f> normals_cam,
             const CameraToMap& camera_to_map, const GridImage& image = {});

  // Same, for points and normals already in the map frame (ground truth),
  // without the footprint skip: they need be no image, and the skip's test
  // needs the camera at the origin.
  void build_map_frame(std::span<const Eigen::Vector3f> points_map,
                       std::span<const Eigen::Vector3f> normals_map);

  [[nodiscard]] std::span<const GridColumn> columns() const { return columns_; }
  [[nodiscard]] std::span<const GridCell> cells() const { return cells_; }
  [[nodiscard]] std::span<const GridCell> cells_of(const GridColumn& column) const {
    return std::span<const GridCell>(cells_).subspan(column.first_cell, column.cell_count);
  }
  // Index into columns() of column (ix, iy), or -1 when it holds no cell.
  // Inline: the labeller's neighbourhood scans call it for every column.
  [[nodiscard]] std::int64_t find_column(std::int32_t ix, std::int32_t iy) const {
    const std::int64_t bx = static_cast<std::int64_t>(ix) - box_min_ix_;
    const std::int64_t by = static_cast<std::int64_t>(iy) - box_min_iy_;
    if (bx < 0 || by < 0 || bx >= box_width_ || by >= box_height_) return -1;
    return box_column_[static_cast<std::size_t>(by * box_width_ + bx)];
  }

  [[nodiscard]] double cell_m() const { return cell_m_; }
  // The path actually used (kSimd and kAvx2 degrade to kScalar without AVX2).
  [[nodiscard]] GridPath path() const { return path_; }
  [[nodiscard]] std::optional<std::int32_t> cell_index(double coordinate_m) const {
    return cell_index_of_scaled(coordinate_m / cell_m_);
  }

 private:
  template <bool kTransform>
  void build_impl(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                  const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, const GridImage& image);
  void accumulate(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                  const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, bool transform,
                  const GridImage& image);

  // Sums as x, y, z and a lane that stays zero, so that a run's sums move
  // between a cell and registers in one 16-byte copy each; the cell's packed
  // key (grid/cell_keys.hpp) is its (ix, iy, iz). 48 bytes: a frame's cells
  // are written in few cache lines.
  struct Accumulator {
    alignas(16) float point_sum[4];
    alignas(16) float normal_sum[4];
    std::uint64_t key;
    std::uint32_t points, normals;
  };
  std::uint32_t find_or_add_cell(std::uint64_t key);
  std::uint32_t enter_run(std::uint64_t key, std::uint64_t left_key, std::uint32_t left_cell);
  void use_slots(std::size_t slots);
  // Home slot of a key: Fibonacci hashing spreads the clustered keys of neighbouring cells.
  [[nodiscard]] std::size_t slot_of(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> (64 - slot_bits_));
  }

  double cell_m_;
  float inv_cell_;
  int skip_min_rows_;
  GridPath path_;
  bool avx512vl_;  // kSimd on an AVX-512 CPU: the key kernel's AVX-512VL build
  // While accumulating: the bounding box of the cells' (ix, iy), and the cell
  // of the run before the last (enter_run).
  std::int32_t min_ix_ = 0, max_ix_ = 0, min_iy_ = 0, max_iy_ = 0;
  std::uint64_t prev_key_ = 0;
  std::uint32_t prev_cell_ = 0;
  // Frame bounding box of column indices (inclusive min, size).
  std::int32_t box_min_ix_ = 0, box_min_iy_ = 0, box_width_ = 0, box_height_ = 0;
  std::vector<std::int32_t> box_column_;       // box cell -> column index or -1
  std::vector<std::uint32_t> box_count_;       // counting-sort scratch
  // The hash: slot -> accumulator index + 1, 0 = empty slot; the key is the
  // accumulator's. Only the first 2^slot_bits_ slots are in use, sized to
  // the frame's cells (build_impl), so a frame touches few cache lines of it.
  std::vector<std::uint32_t> slot_cell_;
  int slot_bits_ = 0;
  std::vector<Accumulator> accumulators_;
  std::vector<std::uint32_t> cell_order_;      // accumulators sorted by (column, z)
  std::vector<GridColumn> columns_;
  std::vector<GridCell> cells_;
};

}  // namespace travd
