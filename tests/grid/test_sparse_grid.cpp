#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <tuple>

#include "grid/sparse_grid.hpp"
#include "support/surfaces.hpp"

using travd::GridConfig;
using travd::SparseGrid;

TEST_CASE("cell indices are floor(coordinate / cell) on both sides of zero", "[grid]") {
  SparseGrid grid(GridConfig{0.04});
  CHECK(grid.cell_index(0.0) == 0);
  CHECK(grid.cell_index(0.039) == 0);
  CHECK(grid.cell_index(0.041) == 1);
  CHECK(grid.cell_index(-0.001) == -1);
  CHECK(grid.cell_index(-0.04 - 1e-9) == -2);
}

TEST_CASE("coordinates beyond the representable cell indices have no cell", "[grid]") {
  SparseGrid grid(GridConfig{0.04});
  const double limit_m = travd::kMaxCellIndex * 0.04;
  CHECK(grid.cell_index(limit_m - 0.02) == travd::kMaxCellIndex - 1);
  CHECK(grid.cell_index(-limit_m + 0.02) == -travd::kMaxCellIndex);
  CHECK_FALSE(grid.cell_index(limit_m + 0.05).has_value());
  CHECK_FALSE(grid.cell_index(-limit_m - 0.05).has_value());
  CHECK_FALSE(grid.cell_index(1e300).has_value());
  CHECK_FALSE(grid.cell_index(-1e300).has_value());
  CHECK_FALSE(grid.cell_index(std::numeric_limits<double>::quiet_NaN()).has_value());
  CHECK_FALSE(grid.cell_index(std::numeric_limits<double>::infinity()).has_value());
}

TEST_CASE("points land in their cells with mean point and mean normal", "[grid]") {
  SparseGrid grid(GridConfig{0.04});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> points = {
      {0.01f, 0.01f, 0.01f}, {0.03f, 0.03f, 0.03f},   // cell (0,0,0)
      {0.01f, 0.01f, 0.25f},                          // cell (0,0,6), same column, higher
      {-0.01f, 0.05f, -0.02f},                        // cell (-1,1,-1)
      {nan, 0.f, 0.f},                                // skipped
  };
  std::vector<Eigen::Vector3f> normals = {
      {0.f, 0.f, 1.f}, {1.f, 0.f, 0.f}, {nan, nan, nan}, {0.f, 1.f, 0.f}, {0.f, 0.f, 1.f}};
  grid.build_map_frame(points, normals);
  REQUIRE(grid.columns().size() == 2);
  REQUIRE(grid.cells().size() == 3);

  const auto c00 = grid.find_column(0, 0);
  REQUIRE(c00 >= 0);
  const auto& column = grid.columns()[static_cast<std::size_t>(c00)];
  REQUIRE(column.cell_count == 2);
  const auto cells = grid.cells_of(column);
  CHECK(cells[0].iz == 0);
  CHECK(cells[1].iz == 6);
  CHECK(cells[0].point_count == 2);
  CHECK(cells[0].mean_point_m.isApprox(Eigen::Vector3f(0.02f, 0.02f, 0.02f)));
  CHECK(cells[0].normal_count == 2);
  CHECK(cells[0].mean_normal.isApprox(Eigen::Vector3f(1.f, 0.f, 1.f).normalized()));
  CHECK(cells[1].normal_count == 0);  // its only normal was NaN
  CHECK(cells[1].mean_normal == Eigen::Vector3f::Zero());

  const auto cm = grid.find_column(-1, 1);
  REQUIRE(cm >= 0);
  CHECK(grid.cells_of(grid.columns()[static_cast<std::size_t>(cm)])[0].iz == -1);
  CHECK(grid.find_column(5, 5) == -1);
  CHECK(grid.find_column(-1, 0) == -1);
}

TEST_CASE("cells of every column are ordered by z and every point is counted once", "[grid]") {
  travd::test::Cloud cloud;
  travd::test::add_plane(cloud, -0.5, 0.5, -0.5, 0.5, 0.0);
  travd::test::add_riser(cloud, 0.1, -0.5, 0.5, 0.0, 0.6, -1.f);
  travd::test::add_plane(cloud, -0.5, 0.5, -0.5, 0.5, 0.8);  // a ceiling
  SparseGrid grid(GridConfig{0.04});
  grid.build_map_frame(cloud.points, cloud.normals);
  std::size_t total = 0;
  for (const auto& column : grid.columns()) {
    const auto cells = grid.cells_of(column);
    for (std::size_t k = 0; k < cells.size(); ++k) {
      total += cells[k].point_count;
      if (k > 0) CHECK(cells[k - 1].iz < cells[k].iz);
      CHECK(grid.cell_index(cells[k].mean_point_m.x()) == column.ix);
      CHECK(grid.cell_index(cells[k].mean_point_m.z()) == cells[k].iz);
    }
    CHECK(grid.find_column(column.ix, column.iy) == &column - grid.columns().data());
  }
  CHECK(total == cloud.points.size());
}

TEST_CASE("camera-frame points are moved into the map frame", "[grid]") {
  // Camera 0.5 m above the map origin looking along map +x (optical z), level.
  travd::CameraToMap camera_to_map = travd::CameraToMap::Identity();
  Eigen::Matrix3d r;
  r << 0, 0, 1,   // map x = camera z
      -1, 0, 0,   // map y = -camera x
      0, -1, 0;   // map z = -camera y
  camera_to_map.linear() = r;
  camera_to_map.translation() = Eigen::Vector3d(0, 0, 0.5);
  std::vector<Eigen::Vector3f> points = {{0.f, 0.5f, 2.0f}};  // 0.5 m below the camera, 2 m ahead
  std::vector<Eigen::Vector3f> normals = {{0.f, -1.f, 0.f}};  // pointing up in the camera frame
  SparseGrid grid(GridConfig{0.04});
  grid.build(points, normals, camera_to_map);
  REQUIRE(grid.cells().size() == 1);
  CHECK(grid.cells()[0].mean_point_m.isApprox(Eigen::Vector3f(2.0f, 0.0f, 0.0f), 1e-5f));
  CHECK(grid.cells()[0].mean_normal.isApprox(Eigen::Vector3f::UnitZ()));
  CHECK(grid.find_column(50, 0) == 0);
}

TEST_CASE("rebuilding reuses the reserved buffers", "[grid]") {
  travd::test::Cloud cloud;
  travd::test::add_plane(cloud, 0.0, 2.0, 0.0, 2.0, 0.0);
  SparseGrid grid(GridConfig{0.04});
  grid.reserve(cloud.points.size(), 100000);
  grid.build_map_frame(cloud.points, cloud.normals);
  const auto* cells_before = grid.cells().data();
  const auto n_before = grid.cells().size();
  grid.build_map_frame(cloud.points, cloud.normals);
  CHECK(grid.cells().data() == cells_before);
  CHECK(grid.cells().size() == n_before);
  CHECK(n_before == 50 * 50);
}

TEST_CASE("an empty or all-invalid frame gives an empty grid", "[grid]") {
  SparseGrid grid(GridConfig{0.04});
  std::vector<Eigen::Vector3f> none;
  grid.build_map_frame(none, none);
  CHECK(grid.columns().empty());
  CHECK(grid.find_column(0, 0) == -1);
}

// The reference the grid's build must equal bit for bit: every point with a
// cell added to its cell in pixel order, one float add per coordinate.
TEST_CASE("every cell's sums are the per-point sums in pixel order, whatever the frame's size", "[grid]") {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.015f);
  std::uniform_int_distribution<int> odds(0, 15);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  SparseGrid grid(GridConfig{0.04});
  // A small frame, a large one (more cells than the table the last frame
  // sized, which grows as it goes), a small one again.
  for (const std::size_t rows : {std::size_t{20}, std::size_t{160}, std::size_t{9}}) {
    const std::size_t width = 250, count = width * rows;
    std::vector<Eigen::Vector3f> points(count), normals(count);
    for (std::size_t i = 0; i < count; ++i) {
      const float u = static_cast<float>(i % width), v = static_cast<float>(i / width);
      // Runs of one cell broken by holes (alone and in stretches), noise
      // flipping points between cells, normals missing inside runs.
      const bool hole = odds(rng) == 0 || (i % 97) < 5;
      points[i] = hole ? Eigen::Vector3f(nan, 0.0f, 0.0f)
                       : Eigen::Vector3f(0.01f * u + noise(rng), 0.012f * v, 0.3f * std::sin(0.05f * u) + noise(rng));
      normals[i] = odds(rng) < 2 ? Eigen::Vector3f(0.0f, nan, 0.0f) : Eigen::Vector3f(noise(rng), noise(rng), 1.0f);
    }
    points.back() = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // the last point has a cell
    struct Sums {
      float p[3] = {0, 0, 0}, n[3] = {0, 0, 0};
      std::uint32_t points = 0, normals = 0;
    };
    std::map<std::tuple<std::int32_t, std::int32_t, std::int32_t>, Sums> reference;
    const auto inv_cell = static_cast<float>(1.0 / 0.04);
    for (std::size_t i = 0; i < count; ++i) {
      if (!points[i].allFinite()) continue;
      const auto index = [&](int a) { return static_cast<std::int32_t>(std::floor(points[i][a] * inv_cell)); };
      Sums& s = reference[{index(0), index(1), index(2)}];
      for (int a = 0; a < 3; ++a) s.p[a] += points[i][a];
      ++s.points;
      if (!normals[i].allFinite()) continue;
      for (int a = 0; a < 3; ++a) s.n[a] += normals[i][a];
      ++s.normals;
    }
    grid.build_map_frame(points, normals);
    REQUIRE(grid.cells().size() == reference.size());
    if (rows == 160) CHECK(grid.cells().size() > 4096);
    std::size_t checked = 0;
    for (const auto& column : grid.columns()) {
      for (const auto& cell : grid.cells_of(column)) {
        const auto it = reference.find({column.ix, column.iy, cell.iz});
        REQUIRE(it != reference.end());
        const Sums& s = it->second;
        REQUIRE(cell.point_count == s.points);
        const Eigen::Vector3f mean = Eigen::Vector3f(s.p[0], s.p[1], s.p[2]) / static_cast<float>(s.points);
        CHECK(std::memcmp(cell.mean_point_m.data(), mean.data(), sizeof mean) == 0);
        const Eigen::Vector3f normal_sum(s.n[0], s.n[1], s.n[2]);
        if (s.normals > 0 && normal_sum.norm() > 1e-3f * static_cast<float>(s.normals)) {
          CHECK(cell.normal_count == s.normals);
          const Eigen::Vector3f normal = normal_sum / normal_sum.norm();
          CHECK(std::memcmp(cell.mean_normal.data(), normal.data(), sizeof normal) == 0);
        }
        ++checked;
      }
    }
    CHECK(checked == reference.size());
  }
}
