#include "label/drop_edges.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

#include "core/cpu_features.hpp"
#include "core/inline_hints.hpp"
#include "grid/sparse_grid.hpp"
#include "label/drop_edges_screen.hpp"

namespace travd {
namespace {

// Sorts by column (ix, then iy) and keeps one entry per column: the first
// under `preferred_first`, which orders the entries of one column.
template <typename ColumnEntry, typename Preference>
void keep_one_per_column(std::vector<ColumnEntry>& entries, Preference preferred_first) {
  std::sort(entries.begin(), entries.end(), [&](const ColumnEntry& a, const ColumnEntry& b) {
    if (a.ix != b.ix) return a.ix < b.ix;
    if (a.iy != b.iy) return a.iy < b.iy;
    return preferred_first(a, b);
  });
  entries.erase(std::unique(entries.begin(), entries.end(),
                            [](const ColumnEntry& a, const ColumnEntry& b) { return a.ix == b.ix && a.iy == b.iy; }),
                entries.end());
}

}  // namespace

void find_drop_edges(const NormalImage& image, const CameraToMap& camera_to_map, double cell_m, double max_step_m,
                     double jump_m_at_1m, std::vector<DropEdge>& out, std::vector<TruncatedColumn>* shadows,
                     double shadow_max_range_m, DropScanPath path) {
  out.clear();
  const int w = image.width_px, h = image.height_px;
  const Eigen::Matrix3f r = camera_to_map.rotation().cast<float>();
  const Eigen::Vector3f t = camera_to_map.translation().cast<float>();
  const auto jump = static_cast<float>(jump_m_at_1m);
  const auto max_step = static_cast<float>(max_step_m);
  const auto inv_cell = static_cast<float>(1.0 / cell_m);
  const auto half_cell = static_cast<float>(0.5 * cell_m);

  const auto shadow_range = static_cast<float>(shadow_max_range_m);
  // A far side lower by less than this is the same surface seen at a slant.
  constexpr float kShadowLowerM = 0.02f;
  // Edge pixels are tens of thousands in a few hundred columns on a real
  // frame: a small direct-mapped set of the columns added skips most repeats
  // and keeps the sort below short (a miss only costs a repeat).
  std::array<std::uint64_t, 1024> added;
  added.fill(~std::uint64_t{0});
  // A column beside a shadow: seen whole, its surroundings are not.
  auto add_shadow_column = [&](const Eigen::Vector3f& p_map) {
    const auto ix = cell_index_of_scaled(p_map.x() * inv_cell), iy = cell_index_of_scaled(p_map.y() * inv_cell);
    if (!ix || !iy) return;
    const std::uint64_t key = (std::uint64_t{static_cast<std::uint32_t>(*ix)} << 32) | static_cast<std::uint32_t>(*iy);
    std::uint64_t& slot = added[(static_cast<std::uint32_t>(*ix) * 73856093u ^ static_cast<std::uint32_t>(*iy) * 19349663u) & 1023u];
    if (slot == key) return;
    slot = key;
    shadows->push_back(TruncatedColumn{*ix, *iy, true});
  };
  auto within_range = [&](std::size_t i) { return image.points_m[i].z() < shadow_range; };
  // Called only for pairs whose far pixel lies beyond the jump threshold: a
  // call on the rare path, so the per-pair check below stays inline (left to
  // itself GCC 12 moved the whole check out of the loop once this grew, +1 ms
  // a 640x480 frame; `travd bench` on fr1_xyz, 2026-12-18).
  // inner: the pair lies inside the image's border (shadows come from such
  // pairs only: a border pixel's column is find_truncated_columns()'s).
  auto test_pair = [&](std::size_t near_i, std::size_t far_i, bool inner) TRAVD_LAMBDA_NOINLINE {
    const Eigen::Vector3f& pn = image.points_m[near_i];
    const Eigen::Vector3f& pf = image.points_m[far_i];
    const Eigen::Vector3f near_map = r * pn + t;
    const Eigen::Vector3f far_map = r * pf + t;
    // Both sides of a shadow whose far side is lower: the ground between them
    // is unseen, next to the near pixel and just before the far one.
    if (shadows != nullptr && inner && far_map.z() < near_map.z() - kShadowLowerM) {
      if (within_range(near_i)) add_shadow_column(near_map);
      if (within_range(far_i)) add_shadow_column(far_map);
    }
    if (!(near_map.z() - far_map.z() > max_step)) return;
    Eigen::Vector2f towards = (far_map - near_map).head<2>();
    const float len = towards.norm();
    if (len < 1e-6f) return;
    const Eigen::Vector2f beyond = near_map.head<2>() + towards * (half_cell / len);
    const auto ix = cell_index_of_scaled(beyond.x() * inv_cell), iy = cell_index_of_scaled(beyond.y() * inv_cell);
    if (!ix || !iy) return;  // beyond the grid's index range: garbage in
    DropEdge e;
    e.ix = *ix;
    e.iy = *iy;
    e.near_z_m = near_map.z();
    e.low_z_m = far_map.z();
    out.push_back(e);
  };
  // The pair (i, i + step); NaN compares false: pairs with an invalid pixel
  // drop out of the jump tests.
  auto check_pair = [&](std::size_t i, std::size_t step, bool inner) TRAVD_LAMBDA_INLINE {
    const float z = image.points_m[i].z();
    const std::size_t other = i + step;
    const float zo = image.points_m[other].z();
    if (zo - z > jump * z * z) {
      test_pair(i, other, inner);
    } else if (z - zo > jump * zo * zo) {
      test_pair(other, i, inner);
    } else if (shadows != nullptr && inner && std::isnan(z) != std::isnan(zo)) {
      // One side returned nothing, and the pixel beyond it neither: a
      // shadow, not a lone dropout. (Interior pairs: both exist.)
      const bool near_is_i = std::isnan(zo);
      const std::size_t near_i = near_is_i ? i : other;
      const std::size_t beyond = near_is_i ? other + step : i - step;
      if (std::isnan(image.points_m[beyond].z()) && within_range(near_i)) {
        add_shadow_column(r * image.points_m[near_i] + t);
      }
    }
  };
  // The per-pair test below runs only where the screen (drop_edges_screen.hpp)
  // flags a pair, in the same order as over every pair: the same output.
  const bool screened = path != DropScanPath::kEveryPair && jump >= 0.0f;
  const bool simd = path == DropScanPath::kScreened && cpu_has_avx2_fma();
  const auto* z_all = reinterpret_cast<const float*>(image.points_m.data()) + 2;
  drop_screen::PairBits bits;
  for (int v = 0; v < h; ++v) {
    const bool has_below = v + 1 < h;
    for (int u0 = 0; u0 < w; u0 += static_cast<int>(drop_screen::kChunk)) {
      const auto n = static_cast<std::size_t>(std::min<int>(static_cast<int>(drop_screen::kChunk), w - u0));
      const std::size_t row_start = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
      // Pairs (u, u + 1) exist up to u = w - 2: the last pixel of the row has none.
      const std::size_t n_right = u0 + static_cast<int>(n) < w ? n : n - 1;
      const std::size_t below = has_below ? static_cast<std::size_t>(w) : 0;
      if (screened) {
        std::size_t right_done = 0, below_done = 0;
        if (simd) {
          drop_screen::flag_pairs_avx2(z_all + 3 * row_start, n, n_right, below, jump, bits, right_done, below_done);
        } else {
          bits = drop_screen::PairBits{};
        }
        drop_screen::flag_pairs_scalar(z_all + 3 * row_start, n, n_right, below, jump, bits, right_done, below_done);
      } else {
        bits = drop_screen::PairBits{};
        for (std::size_t k = 0; k < n; ++k) {
          bits.right[k / 64] |= std::uint64_t{k < n_right} << (k % 64);
          bits.below[k / 64] |= std::uint64_t{has_below} << (k % 64);
        }
      }
      for (std::size_t word = 0; word < (n + 63) / 64; ++word) {
        for (std::uint64_t any = bits.right[word] | bits.below[word]; any != 0; any &= any - 1) {
          const auto b = static_cast<unsigned>(std::countr_zero(any));
          const std::size_t k = 64 * word + b;
          const int u = u0 + static_cast<int>(k);
          const bool inner = u > 0 && v > 0 && u + 2 < w && v + 2 < h;
          const std::size_t i = row_start + k;
          if ((bits.right[word] >> b) & 1u) check_pair(i, 1, inner);
          if ((bits.below[word] >> b) & 1u) check_pair(i, static_cast<std::size_t>(w), inner);
        }
      }
    }
  }
  // The lowest far side of a column is its worst case.
  keep_one_per_column(out, [](const DropEdge& a, const DropEdge& b) { return a.low_z_m < b.low_z_m; });
  if (shadows != nullptr) {  // a border entry wins: its own top may be unseen
    keep_one_per_column(*shadows, [](const TruncatedColumn& a, const TruncatedColumn& b) {
      return !a.seen_whole && b.seen_whole;
    });
  }
}

void find_truncated_columns(const NormalImage& image, const CameraToMap& camera_to_map, double cell_m,
                            std::vector<TruncatedColumn>& out) {
  out.clear();
  const int w = image.width_px, h = image.height_px;
  const Eigen::Matrix3f r = camera_to_map.rotation().cast<float>();
  const Eigen::Vector3f t = camera_to_map.translation().cast<float>();
  const auto inv_cell = static_cast<float>(1.0 / cell_m);
  auto add = [&](int u, int v) {
    const Eigen::Vector3f& p_cam =
        image.points_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
    if (!p_cam.allFinite()) return;
    const Eigen::Vector3f p = r * p_cam + t;
    const auto ix = cell_index_of_scaled(p.x() * inv_cell), iy = cell_index_of_scaled(p.y() * inv_cell);
    if (ix && iy) out.push_back(TruncatedColumn{*ix, *iy});
  };
  for (int u = 0; u < w; ++u) {
    add(u, 0);
    add(u, h - 1);
  }
  for (int v = 1; v + 1 < h; ++v) {
    add(0, v);
    add(w - 1, v);
  }
  keep_one_per_column(out, [](const TruncatedColumn&, const TruncatedColumn&) { return false; });
}

}  // namespace travd
