// The grid's footprint skip (grid/cell_keys.hpp): all kernels drop the same
// points, the ones the formula names on a fronto-parallel plane, only on odd
// rows, and nothing when the cells span fewer rows than the threshold.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "grid/cell_keys.hpp"
#include "grid/sparse_grid.hpp"
#include "key_kernels.hpp"

namespace travd {
namespace {

namespace gd = grid_detail;

struct Keys {
  std::vector<std::uint64_t> keys, has_cell, normal_ok;
  explicit Keys(std::size_t count) : keys(count), has_cell((count + 63) / 64), normal_ok((count + 63) / 64) {}
  gd::KeyBlock block() { return {keys.data(), has_cell.data(), normal_ok.data()}; }
  [[nodiscard]] bool has(std::size_t i) const { return ((has_cell[i / 64] >> (i % 64)) & 1u) != 0; }
};

// Camera-like points (0.3-6 m) with near-unit normals, and garbage in either.
std::vector<float> random_triples(std::mt19937& rng, std::size_t count, bool unit) {
  std::uniform_real_distribution<float> coord(-6.0f, 6.0f);
  std::uniform_int_distribution<int> kind(0, 29);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> v(3 * count);
  for (float& x : v) {
    switch (kind(rng)) {
      case 0: x = nan; break;
      case 1: x = kind(rng) < 15 ? inf : -inf; break;
      case 2: x = coord(rng) * 1e7f; break;
      case 3: x = 1e-40f; break;
      case 4: x = 0.0f; break;
      default: x = unit ? coord(rng) / 6.0f : coord(rng);
    }
  }
  return v;
}

// Points of a width x height image, the plane z = depth_m seen by a pinhole
// camera of focal f_px and principal point (cx, cy); normals towards the camera.
struct Plane {
  std::vector<Eigen::Vector3f> points, normals;
  Plane(int width, int height, double f_px, double cx, double cy, double depth_m) {
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        points.emplace_back(static_cast<float>((u - cx) * depth_m / f_px), static_cast<float>((v - cy) * depth_m / f_px),
                            static_cast<float>(depth_m));
        normals.emplace_back(0.0f, 0.0f, -1.0f);
      }
    }
  }
};

std::uint32_t total_points(const SparseGrid& grid) {
  std::uint32_t n = 0;
  for (const GridCell& c : grid.cells()) n += c.point_count;
  return n;
}

}  // namespace

TEST_CASE("footprint skip: every SIMD kernel drops exactly the scalar reference's points", "[grid][simd]") {
  const std::vector<test::KeyKernel> kernels = test::simd_key_kernels();
  if (kernels.empty()) return;
  std::mt19937 rng(17);
  std::uniform_int_distribution<std::uint64_t> word;
  std::size_t dropped = 0, kept = 0;
  for (const std::size_t count : {std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{9}, std::size_t{63},
                                  std::size_t{64}, std::size_t{77}, std::size_t{256}}) {
    for (const float min_rows : {1.0f, 4.0f, 7.5f}) {
      for (int trial = 0; trial < 200; ++trial) {
        const auto points = random_triples(rng, count, false), normals = random_triples(rng, count, true);
        // Random masks: both parities, runs that start and end inside 8-point steps and words.
        std::vector<std::uint64_t> skippable((count + 63) / 64);
        for (auto& w : skippable) w = trial % 4 == 0 ? ~std::uint64_t{0} : word(rng);
        gd::KeyTransform t;
        t.transform = trial % 2 == 0;
        t.rotation[0][0] = t.rotation[1][1] = t.rotation[2][2] = 1.0f;
        t.translation[2] = 0.3f;
        t.inv_cell = 25.0f;
        t.skip_min_rows = min_rows;
        t.skip_scale = static_cast<float>(0.04 * 525.0);
        if (trial % 3 == 1) {
          // A point exactly at the threshold but for rounding: any difference
          // in the order of the operations between the kernels shows here.
          const float* p = points.data() + 3 * (trial % count);
          const float* n = normals.data() + 3 * (trial % count);
          const double along = std::fabs(double{n[0]} * p[0] + double{n[1]} * p[1] + double{n[2]} * p[2]);
          const double range2 = double{p[0]} * p[0] + double{p[1]} * p[1] + double{p[2]} * p[2];
          const double scale = min_rows * range2 / along;
          if (std::isfinite(scale) && scale > 0.0 && scale < 1e30) t.skip_scale = static_cast<float>(scale);
        }
        Keys a(count), off(count);
        gd::cell_keys_scalar(t, points.data(), normals.data(), count, skippable.data(), a.block());
        gd::cell_keys_scalar(t, points.data(), normals.data(), count, nullptr, off.block());
        INFO("count " << count << " min_rows " << min_rows << " trial " << trial);
        for (const test::KeyKernel& kernel : kernels) {
          Keys b(count);
          kernel.run(t, points.data(), normals.data(), count, skippable.data(), b.block());
          INFO(kernel.name);
          REQUIRE(a.keys == b.keys);
          REQUIRE(a.has_cell == b.has_cell);
          REQUIRE(a.normal_ok == b.normal_ok);
        }
        for (std::size_t i = 0; i < count; ++i) {
          const bool skippable_i = ((skippable[i / 64] >> (i % 64)) & 1u) != 0;
          // Only skippable points with a cell and a finite normal are dropped.
          if (a.has(i) != off.has(i)) {
            REQUIRE(skippable_i);
            REQUIRE(((a.normal_ok[i / 64] >> (i % 64)) & 1u) == 1u);
            REQUIRE(a.keys[i] == gd::kNoCell);
            ++dropped;
          } else if (off.has(i) && skippable_i) {
            REQUIRE(a.keys[i] == off.keys[i]);
            ++kept;
          }
        }
      }
    }
  }
  // Both outcomes occur, so the comparison above is not vacuous.
  CHECK(dropped > 1000);
  CHECK(kept > 1000);
}

TEST_CASE("footprint skip: on a fronto-parallel plane the odd rows inside cell_m f z / |p|^2 >= 4 go", "[grid]") {
  // f = 500 px and 4 cm cells: cell_m f = 20 exactly in float. At z = 4 m a
  // cell spans 20 z / |p|^2 rows, >= 4 inside the disc x^2 + y^2 <= 4 m^2,
  // 250 px around the principal point; on the optical axis at z = 5 m it is
  // exactly 4 (the threshold, which drops: >=).
  const int width = 637, height = 480;  // odd width: rows start inside 8-point steps and words
  const double f = 500.0, cx = 318.0, cy = 241.0;
  std::vector<test::KeyKernel> kernels = test::simd_key_kernels();
  kernels.insert(kernels.begin(), test::KeyKernel{"scalar", gd::cell_keys_scalar});
  for (const test::KeyKernel& kernel : kernels) {
    for (const double depth : {4.0, 5.0}) {
      const Plane plane(width, height, f, cx, cy, depth);
      const std::size_t count = plane.points.size();
      std::vector<std::uint64_t> odd((count + 63) / 64, 0);
      for (std::size_t i = 0; i < count; ++i) {
        if ((i / width) % 2 == 1) odd[i / 64] |= std::uint64_t{1} << (i % 64);
      }
      gd::KeyTransform t;
      t.inv_cell = 25.0f;
      t.skip_min_rows = 4.0f;
      t.skip_scale = static_cast<float>(0.04 * f);
      REQUIRE(t.skip_scale == 20.0f);
      Keys k(count);
      kernel.run(t, plane.points[0].data(), plane.normals[0].data(), count, odd.data(), k.block());
      std::size_t dropped = 0, near_threshold = 0;
      for (std::size_t i = 0; i < count; ++i) {
        const Eigen::Vector3d p = plane.points[i].cast<double>();
        const double rows = 20.0 * p.z() / p.squaredNorm();
        if (std::fabs(rows - 4.0) < 1e-4 && !(p.x() == 0.0 && p.y() == 0.0)) {
          ++near_threshold;  // float rounding decides: not the formula's to say
          continue;
        }
        const bool expect_dropped = (i / width) % 2 == 1 && rows >= 4.0;
        INFO(kernel.name << " depth " << depth << " pixel " << i % width << "," << i / width << " rows " << rows);
        REQUIRE(k.has(i) == !expect_dropped);
        dropped += expect_dropped ? 1u : 0u;
      }
      CHECK(near_threshold < 200);  // a ring ~0.03 px wide at 4 m, a few pixels at 5 m
      if (depth == 4.0) {
        CHECK(dropped > 90000);  // about half the disc of radius 250 px: pi 250^2 / 2
        CHECK(dropped < 100000);
      } else {
        CHECK(dropped == 1);  // the optical axis pixel (318, 241), exactly at the threshold
        CHECK_FALSE(k.has(241 * width + 318));
      }
    }
  }
}

TEST_CASE("footprint skip: SparseGrid drops odd rows only, and nothing from a far plane or when off", "[grid]") {
  const int width = 637, height = 480;
  const double f = 500.0, cx = 318.0, cy = 241.0;
  const GridImage image{static_cast<std::size_t>(width), f};
  const CameraToMap pose = CameraToMap::Identity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const GridPath path : {GridPath::kScalar, GridPath::kSimd, GridPath::kAvx2}) {
    SparseGrid grid(GridConfig{0.04, 4}, path), off(GridConfig{0.04, 0}, path);
    // One valid row at a time, on the optical axis's rows: at 4 m every pixel
    // of rows 240-242 is inside the disc, so an odd row loses all its points.
    for (const int row : {240, 241, 242}) {
      Plane plane(width, height, f, cx, cy, 4.0);
      for (std::size_t i = 0; i < plane.points.size(); ++i) {
        if (static_cast<int>(i / width) != row) plane.points[i].setConstant(nan);
      }
      grid.build(plane.points, plane.normals, pose, image);
      INFO("row " << row);
      // Only pixels with |u - cx| <= 250 px are inside the disc.
      const std::uint32_t inside = 2 * 250 + 1;
      CHECK(total_points(grid) == (row % 2 == 1 ? static_cast<std::uint32_t>(width) - inside : width));
      // Without the image (or as map-frame points) the skip does not apply.
      grid.build(plane.points, plane.normals, pose);
      CHECK(total_points(grid) == static_cast<std::uint32_t>(width));
      grid.build_map_frame(plane.points, plane.normals);
      CHECK(total_points(grid) == static_cast<std::uint32_t>(width));
    }
    // At 6 m a cell spans at most 20 / 6 < 4 rows: nothing goes.
    const Plane far(width, height, f, cx, cy, 6.0);
    grid.build(far.points, far.normals, pose, image);
    CHECK(total_points(grid) == static_cast<std::uint32_t>(width * height));
    // Switched off, the near plane keeps every point.
    const Plane near(width, height, f, cx, cy, 4.0);
    off.build(near.points, near.normals, pose, image);
    CHECK(total_points(off) == static_cast<std::uint32_t>(width * height));
    grid.build(near.points, near.normals, pose, image);
    CHECK(total_points(grid) < static_cast<std::uint32_t>(width * height) - 90000);
  }
}

}  // namespace travd
