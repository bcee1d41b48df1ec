#include "label/drop_edges.hpp"

#include <algorithm>
#include <cmath>

#include "grid/sparse_grid.hpp"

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
                     double jump_m_at_1m, std::vector<DropEdge>& out) {
  out.clear();
  const int w = image.width_px, h = image.height_px;
  const Eigen::Matrix3f r = camera_to_map.rotation().cast<float>();
  const Eigen::Vector3f t = camera_to_map.translation().cast<float>();
  const auto jump = static_cast<float>(jump_m_at_1m);
  const auto max_step = static_cast<float>(max_step_m);
  const auto inv_cell = static_cast<float>(1.0 / cell_m);
  const auto half_cell = static_cast<float>(0.5 * cell_m);

  // Called only for pairs whose far pixel lies beyond the jump threshold.
  auto test_pair = [&](std::size_t near_i, std::size_t far_i) {
    const Eigen::Vector3f& pn = image.points_m[near_i];
    const Eigen::Vector3f& pf = image.points_m[far_i];
    const Eigen::Vector3f near_map = r * pn + t;
    const Eigen::Vector3f far_map = r * pf + t;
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
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      const float z = image.points_m[i].z();
      // NaN compares false: pairs with an invalid pixel drop out here.
      auto check = [&](std::size_t other) {
        const float zo = image.points_m[other].z();
        if (zo - z > jump * z * z) {
          test_pair(i, other);
        } else if (z - zo > jump * zo * zo) {
          test_pair(other, i);
        }
      };
      if (u + 1 < w) check(i + 1);
      if (v + 1 < h) check(i + static_cast<std::size_t>(w));
    }
  }
  // The lowest far side of a column is its worst case.
  keep_one_per_column(out, [](const DropEdge& a, const DropEdge& b) { return a.low_z_m < b.low_z_m; });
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
