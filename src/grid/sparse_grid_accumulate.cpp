// SparseGrid's pass 1: every point with a cell added to it (see sparse_grid.hpp).

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>

#include "grid/cell_keys.hpp"
#include "grid/sparse_grid.hpp"

namespace travd {
namespace {

namespace gd = grid_detail;

// Points per block of keys: the keys and bits (2.1 KB) stay in L1 and so do
// the block's points and normals (6 KB) between the two passes over them.
constexpr std::size_t kKeyBlock = 256;

// x, y, z and a zero lane (GCC vector extension: SSE on x86-64, NEON on arm).
using Sum4 = float __attribute__((vector_size(16)));
using Mask4 = std::int32_t __attribute__((vector_size(16)));

// The xyz triple at p and a zero lane, from one 16-byte load: it reads p[3]
// too, so never for the last triple of an array. Adding the +0.0 lane
// leaves lane 3 of a sum +0.0 and x, y, z are the triple's own.
Sum4 load_xyz0(const float* p) {
  Sum4 v;
  std::memcpy(&v, p, sizeof v);
  return reinterpret_cast<Sum4>(reinterpret_cast<Mask4>(v) & Mask4{-1, -1, -1, 0});
}

template <typename Accumulator>
void load_sums(const Accumulator& a, Sum4& point_sum, Sum4& normal_sum, std::uint32_t& points, std::uint32_t& normals) {
  std::memcpy(&point_sum, a.point_sum, sizeof point_sum);
  std::memcpy(&normal_sum, a.normal_sum, sizeof normal_sum);
  points = a.points;
  normals = a.normals;
}
template <typename Accumulator>
void store_sums(Accumulator& a, const Sum4& point_sum, const Sum4& normal_sum, std::uint32_t points,
                std::uint32_t normals) {
  std::memcpy(a.point_sum, &point_sum, sizeof point_sum);
  std::memcpy(a.normal_sum, &normal_sum, sizeof normal_sum);
  a.points = points;
  a.normals = normals;
}

// Sets bits [begin, end) of a block's bit words.
void set_bits(std::uint64_t* words, std::size_t begin, std::size_t end) {
  while (begin < end) {
    const std::size_t w = begin / 64, stop = std::min(end, 64 * (w + 1)), n = stop - begin;
    words[w] |= (n == 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << n) - 1)) << (begin % 64);
    begin = stop;
  }
}

// The points of block [start, start + count) on odd rows of an image
// width_px wide: a block spans a row or two, so a loop over its row pieces.
// row and row_end (the last row reached and the pixel after it) carry over
// from block to block: no division per block.
void odd_row_bits(std::size_t start, std::size_t count, std::size_t width_px, std::size_t& row,
                  std::size_t& row_end, std::uint64_t* words) {
  std::fill_n(words, (count + 63) / 64, std::uint64_t{0});
  for (std::size_t i = 0; i < count;) {
    const std::size_t pixel = start + i;
    while (pixel >= row_end) {
      ++row;
      row_end += width_px;
    }
    const std::size_t n = std::min(count - i, row_end - pixel);
    if (row % 2 == 1) set_bits(words, i, i + n);
    i += n;
  }
}

}  // namespace

// The cell of a run of points starting after a run in left_cell. Noise flips
// many points between two neighbouring cells, so the cell of the run before
// the left one is tried before the hash.
std::uint32_t SparseGrid::enter_run(std::uint64_t key, std::uint64_t left_key, std::uint32_t left_cell) {
  if (key == prev_key_) {
    const std::uint32_t cell = prev_cell_;
    prev_key_ = left_key;
    prev_cell_ = left_cell;
    return cell;
  }
  prev_key_ = left_key;
  prev_cell_ = left_cell;
  return find_or_add_cell(key);
}

// Pass 1 of a build: every point with a cell added to it, in pixel order. A
// run of points in one cell adds to sums in registers, which are the cell's
// sums loaded at the run's start and stored at its end: the same additions
// in the same order as adding each point to the cell itself (a lane of a
// vector add is the scalar IEEE add).
void SparseGrid::accumulate(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                            const Eigen::Matrix3f& rotation, const Eigen::Vector3f& translation, bool transform,
                            const GridImage& image) {
  gd::KeyTransform kt;
  kt.transform = transform;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) kt.rotation[a][b] = rotation(a, b);
    kt.translation[a] = translation[a];
  }
  kt.inv_cell = inv_cell_;
  // The footprint skip needs camera-frame points laid out as an image
  // (build(), not build_map_frame(): see sparse_grid.hpp).
  const bool skip = transform && skip_min_rows_ > 0 && image.width_px > 0 && image.focal_px > 0.0;
  if (skip) {
    kt.skip_min_rows = static_cast<float>(skip_min_rows_);
    kt.skip_scale = static_cast<float>(cell_m_ * image.focal_px);
  }
  const auto* point_f = reinterpret_cast<const float*>(points.data());
  const auto* normal_f = reinterpret_cast<const float*>(normals.data());
  min_ix_ = min_iy_ = std::numeric_limits<std::int32_t>::max();
  max_ix_ = max_iy_ = std::numeric_limits<std::int32_t>::min();
  prev_key_ = gd::kNoCell;
  std::array<std::uint64_t, kKeyBlock> keys;
  std::array<std::uint64_t, kKeyBlock / 64> has_cell, normal_ok, odd_rows;
  const gd::KeyBlock out{keys.data(), has_cell.data(), normal_ok.data()};
  const auto kernel = path_ == GridPath::kScalar ? gd::cell_keys_scalar
                      : avx512vl_                 ? gd::cell_keys_avx512vl
                                                  : gd::cell_keys_avx2;
  std::uint64_t run_key = gd::kNoCell;
  std::uint32_t run_cell = 0;
  Sum4 point_sum{}, normal_sum{};
  std::uint32_t n_points = 0, n_normals = 0;
  const auto start_run = [&](std::uint64_t key) {
    if (run_key != gd::kNoCell) store_sums(accumulators_[run_cell], point_sum, normal_sum, n_points, n_normals);
    run_cell = enter_run(key, run_key, run_cell);
    run_key = key;
    load_sums(accumulators_[run_cell], point_sum, normal_sum, n_points, n_normals);
  };
  // The frame's last point is added after the loop, from three loads
  // (load_xyz0 would read past the arrays).
  std::size_t row = 0, row_end = image.width_px;  // odd_row_bits
  bool last_has_cell = false;
  std::size_t last_in_block = 0;
  for (std::size_t start = 0; start < points.size(); start += kKeyBlock) {
    const std::size_t count = std::min(kKeyBlock, points.size() - start);
    if (skip) odd_row_bits(start, count, image.width_px, row, row_end, odd_rows.data());
    kernel(kt, point_f + 3 * start, normal_f + 3 * start, count, skip ? odd_rows.data() : nullptr, out);
    if (start + count == points.size()) {
      last_in_block = count - 1;
      const std::uint64_t bit = std::uint64_t{1} << (last_in_block % 64);
      last_has_cell = (has_cell[last_in_block / 64] & bit) != 0;
      has_cell[last_in_block / 64] &= ~bit;
    }
    for (std::size_t w = 0; w < (count + 63) / 64; ++w) {
      const std::uint64_t normal_bits = normal_ok[w];
      const float* p_w = point_f + 3 * (start + 64 * w);
      const float* n_w = normal_f + 3 * (start + 64 * w);
      const std::uint64_t* key_w = keys.data() + 64 * w;
      // A stretch of consecutive points with a cell at a time, as far as its
      // key stays the run's: one loop exit per run, not a test per point.
      for (std::uint64_t bits = has_cell[w]; bits != 0;) {
        const auto b = static_cast<unsigned>(std::countr_zero(bits));
        if (key_w[b] != run_key) [[unlikely]] start_run(key_w[b]);
        // The stretch of consecutive points from b with a cell and, like
        // point b, a normal or none.
        const bool with_normals = ((normal_bits >> b) & 1u) != 0;
        const std::uint64_t after = ~((bits & (with_normals ? normal_bits : ~normal_bits)) >> b);
        const unsigned end = after == 0 ? 64 : b + static_cast<unsigned>(std::countr_zero(after));
        unsigned i = b + 1;
        point_sum += load_xyz0(p_w + 3 * b);
        if (with_normals) {
          normal_sum += load_xyz0(n_w + 3 * b);
          for (; i < end && key_w[i] == run_key; ++i) {
            point_sum += load_xyz0(p_w + 3 * i);
            normal_sum += load_xyz0(n_w + 3 * i);
          }
          n_normals += i - b;
        } else {
          for (; i < end && key_w[i] == run_key; ++i) point_sum += load_xyz0(p_w + 3 * i);
        }
        n_points += i - b;
        bits = i == 64 ? 0 : bits & (~std::uint64_t{0} << i);
      }
    }
  }
  if (last_has_cell) {
    const std::uint64_t key = keys[last_in_block];
    if (key != run_key) start_run(key);
    const float* p = point_f + 3 * (points.size() - 1);
    const float* n = normal_f + 3 * (points.size() - 1);
    point_sum += Sum4{p[0], p[1], p[2], 0.0f};
    ++n_points;
    if ((normal_ok[last_in_block / 64] >> (last_in_block % 64)) & 1u) {
      normal_sum += Sum4{n[0], n[1], n[2], 0.0f};
      ++n_normals;
    }
  }
  if (run_key != gd::kNoCell) store_sums(accumulators_[run_cell], point_sum, normal_sum, n_points, n_normals);
}

}  // namespace travd
