// The grid's cell keys: the AVX2 kernel and its AVX-512VL build agree
// exactly with the scalar reference, the reference with the Eigen product it
// replaced, and a whole grid built on any path is the same bit for bit.

#include <catch2/catch.hpp>

#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "grid/cell_keys.hpp"
#include "grid/sparse_grid.hpp"
#include "key_kernels.hpp"

namespace travd {
namespace {

namespace gd = grid_detail;

// Points a camera sees (0.3-6 m), many on cell boundaries, and garbage:
// NaN, infinities, huge and denormal values.
std::vector<float> random_triples(std::mt19937& rng, std::size_t count) {
  std::uniform_real_distribution<float> coord(-6.0f, 6.0f);
  std::uniform_int_distribution<int> kind(0, 19), cell(-150, 150);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> v(3 * count);
  for (float& x : v) {
    switch (kind(rng)) {
      case 0: x = nan; break;
      case 1: x = kind(rng) < 10 ? inf : -inf; break;
      case 2: x = coord(rng) * 1e7f; break;  // beyond the representable cells
      case 3: x = static_cast<float>(cell(rng)) * 0.04f; break;  // on a boundary
      case 4: x = std::nextafter(static_cast<float>(cell(rng)) * 0.04f, 0.0f); break;
      case 5: x = 1e-40f; break;
      default: x = coord(rng);
    }
  }
  return v;
}

struct Keys {
  std::vector<std::uint64_t> keys, has_cell, normal_ok;
  explicit Keys(std::size_t count) : keys(count), has_cell((count + 63) / 64), normal_ok((count + 63) / 64) {}
  gd::KeyBlock block() { return {keys.data(), has_cell.data(), normal_ok.data()}; }
};

gd::KeyTransform random_transform(std::mt19937& rng, bool transform) {
  std::uniform_real_distribution<double> angle(-3.1, 3.1), offset(-2.0, 2.0);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  gd::KeyTransform t;
  t.transform = transform;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) t.rotation[a][b] = static_cast<float>(r(a, b));
    t.translation[a] = static_cast<float>(offset(rng));
  }
  t.inv_cell = static_cast<float>(1.0 / 0.04);
  return t;
}

}  // namespace

TEST_CASE("cell keys: every SIMD kernel matches the scalar reference exactly", "[grid][simd]") {
  const std::vector<test::KeyKernel> kernels = test::simd_key_kernels();
  std::mt19937 rng(7);
  // Counts that are and are not multiples of the 8-point step and the 64-bit words.
  for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{63},
                                  std::size_t{64}, std::size_t{77}, std::size_t{256}}) {
    for (const bool transform : {true, false}) {
      for (int trial = 0; trial < 200; ++trial) {
        const auto points = random_triples(rng, count), normals = random_triples(rng, count);
        const gd::KeyTransform t = random_transform(rng, transform);
        Keys a(count);
        gd::cell_keys_scalar(t, points.data(), normals.data(), count, nullptr, a.block());
        for (const test::KeyKernel& kernel : kernels) {
          Keys b(count);
          kernel.run(t, points.data(), normals.data(), count, nullptr, b.block());
          INFO(kernel.name << " count " << count << " transform " << transform << " trial " << trial);
          REQUIRE(a.keys == b.keys);
          REQUIRE(a.has_cell == b.has_cell);
          REQUIRE(a.normal_ok == b.normal_ok);
        }
      }
    }
  }
}

TEST_CASE("cell keys: the reference computes the Eigen product the grid used before", "[grid]") {
  std::mt19937 rng(11);
  const std::size_t count = 4096;
  const auto points = random_triples(rng, count), normals = random_triples(rng, count);
  for (int trial = 0; trial < 20; ++trial) {
    const gd::KeyTransform t = random_transform(rng, true);
    Keys k(count);
    gd::cell_keys_scalar(t, points.data(), normals.data(), count, nullptr, k.block());
    Eigen::Matrix3f r;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r(a, b) = t.rotation[a][b];
    const Eigen::Vector3f tr(t.translation[0], t.translation[1], t.translation[2]);
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3f p_in(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
      const Eigen::Vector3f s = (r * p_in + tr) * t.inv_cell;
      const bool has = p_in.allFinite() && s.cwiseAbs().maxCoeff() < gd::kMaxIndexF;
      INFO("point " << i);
      REQUIRE(((k.has_cell[i / 64] >> (i % 64)) & 1u) == (has ? 1u : 0u));
      if (!has) {
        CHECK(k.keys[i] == gd::kNoCell);
        continue;
      }
      const auto floor_i = [](float v) { return static_cast<std::int32_t>(std::floor(v)); };
      CHECK(k.keys[i] == gd::pack_cell_key(floor_i(s.x()), floor_i(s.y()), floor_i(s.z())));
      CHECK(gd::unpack_cell_index(k.keys[i], 2) == floor_i(s.x()));
      CHECK(gd::unpack_cell_index(k.keys[i], 0) == floor_i(s.z()));
      const bool normal = Eigen::Vector3f(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]).allFinite();
      CHECK(((k.normal_ok[i / 64] >> (i % 64)) & 1u) == (normal ? 1u : 0u));
    }
  }
}

TEST_CASE("grid: the SIMD and scalar paths build the same grid bit for bit", "[grid][simd]") {
  std::mt19937 rng(3);
  // A frame-sized cloud in runs, as a depth image has them: points along a
  // noisy line, so neighbours share cells and runs flip between cells.
  const std::size_t count = 640 * 37 + 5;
  std::vector<Eigen::Vector3f> points(count), normals(count);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::uniform_int_distribution<int> hole(0, 30);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < count; ++i) {
    const float u = static_cast<float>(i % 640) / 640.0f - 0.5f, v = static_cast<float>(i / 640) / 37.0f;
    points[i] = hole(rng) == 0 ? Eigen::Vector3f(nan, nan, nan) : Eigen::Vector3f(u * 2.0f, v + noise(rng), 1.5f + noise(rng));
    normals[i] = hole(rng) == 0 ? Eigen::Vector3f(nan, 0.0f, 0.0f) : Eigen::Vector3f(noise(rng), -1.0f, noise(rng)).normalized();
  }
  CameraToMap pose = CameraToMap::Identity();
  pose.linear() = Eigen::AngleAxisd(-1.9, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.1, -0.2, 0.5);
  SparseGrid scalar(GridConfig{}, GridPath::kScalar);
  CHECK(scalar.path() == GridPath::kScalar);
  // kSimd runs the AVX-512VL build where the CPU has it, kAvx2 the AVX2 one.
  for (const GridPath path : {GridPath::kSimd, GridPath::kAvx2}) {
    SparseGrid simd(GridConfig{}, path);
    if (simd.path() != path) WARN("CPU without AVX2/FMA: comparing the scalar path with itself");
    for (const bool map_frame : {false, true}) {
      if (map_frame) {
        scalar.build_map_frame(points, normals);
        simd.build_map_frame(points, normals);
      } else {
        scalar.build(points, normals, pose);
        simd.build(points, normals, pose);
      }
      INFO("path " << static_cast<int>(path) << " map frame " << map_frame);
      REQUIRE(scalar.cells().size() > 100);
      REQUIRE(scalar.columns().size() == simd.columns().size());
      REQUIRE(scalar.cells().size() == simd.cells().size());
      CHECK(std::memcmp(scalar.columns().data(), simd.columns().data(), scalar.columns().size_bytes()) == 0);
      CHECK(std::memcmp(scalar.cells().data(), simd.cells().data(), scalar.cells().size_bytes()) == 0);
    }
  }
}

}  // namespace travd
