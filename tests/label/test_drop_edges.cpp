// find_drop_edges(): the screened passes (AVX2, the default, and the scalar
// screen) give exactly what the per-pair test over every pair gives, the
// screen flags every pair the test could act on, and the AVX2 screen sets
// the scalar reference's bits.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/cpu_features.hpp"
#include "label/drop_edges.hpp"
#include "label/drop_edges_screen.hpp"
#include "core/angles.hpp"

namespace travd {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// A depth image of surfaces with jumps (some just above or below the
// threshold), holes, runs of no return and garbage, seen by a camera 0.5 m up
// looking down 20 degrees.
NormalImage random_image(std::mt19937& rng, int w, int h, float jump) {
  NormalImage image;
  image.resize(w, h);
  std::uniform_real_distribution<float> depth(0.3f, 6.0f), unit(0.0f, 1.0f);
  std::uniform_int_distribution<int> kind(0, 39);
  float z = depth(rng);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      float zi = z;
      switch (kind(rng)) {
        case 0: case 1: zi = kNan; break;
        case 2: z = depth(rng); zi = z; break;                       // a new surface
        case 3: zi = z * (1.0f + jump * z); break;                   // at the threshold
        case 4: zi = std::nextafter(z + jump * z * z, kInf); break;  // just beyond it
        case 5: zi = unit(rng) < 0.5f ? kInf : -kInf; break;
        case 6: zi = unit(rng) < 0.5f ? 0.0f : -depth(rng); break;
        case 7: zi = 1e-20f; break;
        default: z *= 1.0f + 0.002f * (unit(rng) - 0.5f); zi = z;    // the same surface, noisy
      }
      const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      image.points_m[i] = Eigen::Vector3f((static_cast<float>(u) - 0.5f * static_cast<float>(w)) * zi / 500.0f,
                                          (static_cast<float>(v) - 0.5f * static_cast<float>(h)) * zi / 500.0f, zi);
    }
  }
  return image;
}

CameraToMap tilted_camera() {
  CameraToMap camera_to_map = CameraToMap::Identity();
  const double pitch = travd::radians_from_degrees(20.0);
  Eigen::Matrix3d optical_to_level;
  optical_to_level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  camera_to_map.linear() = optical_to_level * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  camera_to_map.translation() = Eigen::Vector3d(0, 0, 0.5);
  return camera_to_map;
}

bool same(const std::vector<DropEdge>& a, const std::vector<DropEdge>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].ix != b[k].ix || a[k].iy != b[k].iy || std::memcmp(&a[k].near_z_m, &b[k].near_z_m, 4) != 0 ||
        std::memcmp(&a[k].low_z_m, &b[k].low_z_m, 4) != 0) {
      return false;
    }
  }
  return true;
}

bool same(const std::vector<TruncatedColumn>& a, const std::vector<TruncatedColumn>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].ix != b[k].ix || a[k].iy != b[k].iy || a[k].seen_whole != b[k].seen_whole) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("the screened drop-edge pass equals the test over every pair", "[label][drop][screen]") {
  std::mt19937 rng(20261218);
  const CameraToMap camera_to_map = tilted_camera();
  // Widths below, at and beyond the screen's chunk; one row, one column.
  const int sizes[][2] = {{640, 6}, {257, 9}, {256, 5}, {300, 1}, {1, 40}, {2, 2}, {37, 23}};
  std::size_t drops_seen = 0, shadows_seen = 0;
  for (const auto& size : sizes) {
    for (const float jump : {0.03f, 0.0f, 0.5f, -0.03f, kNan}) {
      const NormalImage image = random_image(rng, size[0], size[1], std::isnan(jump) ? 0.03f : jump);
      for (const bool with_shadows : {true, false}) {
        std::vector<DropEdge> drops_ref;
        std::vector<TruncatedColumn> shadows_ref;
        if (with_shadows) find_truncated_columns(image, camera_to_map, 0.04, shadows_ref);
        const std::vector<TruncatedColumn> border = shadows_ref;
        find_drop_edges(image, camera_to_map, 0.04, 0.10, jump, drops_ref, with_shadows ? &shadows_ref : nullptr,
                        3.0, DropScanPath::kEveryPair);
        for (const DropScanPath path : {DropScanPath::kScreened, DropScanPath::kScreenedScalar}) {
          std::vector<DropEdge> drops;
          std::vector<TruncatedColumn> shadows = border;
          find_drop_edges(image, camera_to_map, 0.04, 0.10, jump, drops, with_shadows ? &shadows : nullptr, 3.0,
                          path);
          INFO("image " << size[0] << "x" << size[1] << ", jump " << jump << ", shadows " << with_shadows
                        << ", path " << static_cast<int>(path));
          CHECK(same(drops_ref, drops));
          CHECK(same(shadows_ref, shadows));
        }
        drops_seen += drops_ref.size();
        shadows_seen += shadows_ref.size();
      }
    }
  }
  // The scenes exercise both outputs.
  CHECK(drops_seen > 100);
  CHECK(shadows_seen > 100);
}

TEST_CASE("the drop-edge screen flags every pair the per-pair test acts on", "[label][drop][screen]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> depth(0.3f, 6.0f), rel(-0.2f, 0.2f);
  const float jump = 0.03f, s = drop_screen::kSlack * jump;
  std::size_t jumps = 0;
  for (int k = 0; k < 200000; ++k) {
    const float z = depth(rng);
    // Around the threshold, to the last ulp either side.
    float zo = z + (k % 2 == 0 ? 1.0f : -1.0f) * jump * z * z * (1.0f + rel(rng) * 0.05f);
    if (k % 3 == 0) zo = std::nextafter(z + jump * z * z, k % 6 == 0 ? kInf : 0.0f);
    const bool acts = zo - z > jump * z * z || z - zo > jump * zo * zo;
    jumps += acts ? 1 : 0;
    if (acts) REQUIRE(drop_screen::candidate(z, zo, s));
  }
  CHECK(jumps > 50000);
  CHECK(drop_screen::candidate(1.0f, kNan, s));
  CHECK(drop_screen::candidate(kNan, 1.0f, s));
  CHECK_FALSE(drop_screen::candidate(kNan, kNan, s));
  CHECK_FALSE(drop_screen::candidate(2.0f, 2.001f, s));
}

TEST_CASE("the AVX2 drop-edge screen sets exactly the scalar screen's bits", "[label][drop][screen]") {
  if (!cpu_has_avx2_fma()) {
    WARN("no AVX2 on this CPU: the AVX2 screen is not run (nor compared)");
    return;
  }
  std::mt19937 rng(11);
  for (const float jump : {0.03f, 0.0f, 1e-30f, 3e38f}) {
    // One row with and one without a row below, every chunk length and end.
    const NormalImage image = random_image(rng, static_cast<int>(drop_screen::kChunk) + 9, 2, 0.03f);
    const auto* z = reinterpret_cast<const float*>(image.points_m.data()) + 2;
    for (std::size_t n = 1; n <= drop_screen::kChunk; ++n) {
      for (const std::size_t n_right : {n, n - 1}) {
        for (const std::size_t below : {std::size_t{0}, static_cast<std::size_t>(image.width_px)}) {
          drop_screen::PairBits simd{}, scalar{};
          std::size_t right_done = 0, below_done = 0;
          drop_screen::flag_pairs_avx2(z, n, n_right, below, jump, simd, right_done, below_done);
          drop_screen::flag_pairs_scalar(z, n, n_right, below, jump, simd, right_done, below_done);
          drop_screen::flag_pairs_scalar(z, n, n_right, below, jump, scalar);
          INFO("n " << n << ", n_right " << n_right << ", below " << below << ", jump " << jump);
          REQUIRE(right_done <= n_right);
          REQUIRE(below_done <= n);
          for (std::size_t w = 0; w < drop_screen::kChunk / 64; ++w) {
            REQUIRE(simd.right[w] == scalar.right[w]);
            REQUIRE(simd.below[w] == scalar.below[w]);
          }
        }
      }
    }
  }
}

}  // namespace travd
