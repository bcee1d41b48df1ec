// NormalsConfig::evaluate_every_nth_row = 2: only even rows' windows are
// evaluated. Checked on every path (scalar, the AVX2 build, kSimd) against the
// full evaluation of the same path: points everywhere and even rows' normals
// bit for bit; an odd-row pixel's normal is the one above, turned towards the
// camera for its own point, where both pixels hold depth and that normal is
// valid, else NaN; the scalar and SIMD paths give the same validity mask.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"

namespace travd {
namespace {

NormalImage estimate(const Intrinsics& k, NormalsPath path, int nth_row, const DepthImage& depth) {
  NormalsConfig config;
  config.evaluate_every_nth_row = nth_row;
  NormalEstimator estimator(config, k, path);
  NormalImage out;
  estimator.compute(depth, out);
  return out;
}

bool same_bits(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct RowCheck {
  std::size_t point_diffs = 0;      // any pixel: point differs from the full evaluation
  std::size_t even_diffs = 0;       // even rows: normal differs from the full evaluation
  std::size_t odd_rule_breaks = 0;  // odd rows: normal is not the rule's
  std::size_t odd_copied = 0;       // odd rows: valid normals (the rule copied one)
};

RowCheck check_rows(const NormalImage& full, const NormalImage& rows) {
  RowCheck c;
  const int w = full.width_px;
  for (int v = 0; v < full.height_px; ++v) {
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v * w + u);
      if (!same_bits(full.points_m[i], rows.points_m[i])) ++c.point_diffs;
      if (v % 2 == 0) {
        if (!same_bits(full.normals[i], rows.normals[i])) ++c.even_diffs;
        continue;
      }
      const Eigen::Vector3f& n = rows.normals[i];
      const Eigen::Vector3f& above = rows.normals[i - static_cast<std::size_t>(w)];
      const Eigen::Vector3f& p = rows.points_m[i];
      const bool copies = std::isfinite(p.z()) && std::isfinite(above.x());
      if (!copies) {
        if (!std::isnan(n.x()) || !std::isnan(n.y()) || !std::isnan(n.z())) ++c.odd_rule_breaks;
        continue;
      }
      ++c.odd_copied;
      const bool same = same_bits(n, above);
      const bool flipped = same_bits(n, Eigen::Vector3f(-above));
      // The sign test: n . p <= 0 (to float rounding), and a flip only where it was needed.
      const double tolerance = 1e-6 * p.cast<double>().norm();
      const double dot = n.cast<double>().dot(p.cast<double>());
      const double dot_above = above.cast<double>().dot(p.cast<double>());
      if (!(same || flipped) || dot > tolerance || (flipped && dot_above < -tolerance)) {
        ++c.odd_rule_breaks;
      }
    }
  }
  return c;
}

std::size_t mask_mismatches(const NormalImage& a, const NormalImage& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.normals.size(); ++i) {
    n += std::isfinite(a.normals[i].x()) != std::isfinite(b.normals[i].x()) ? 1 : 0;
  }
  return n;
}

}  // namespace

TEST_CASE("normals: every 2nd row evaluated equals the full evaluation there, copies the row above elsewhere",
          "[normals][unit]") {
  const test::FloorBoxScene scene;
  unsigned seed = 11;
  for (const Intrinsics& k : {Intrinsics::kinect_default(640, 480), Intrinsics::kinect_default(203, 157),
                              Intrinsics::kinect_default(8, 31)}) {
    INFO(k.width_px << "x" << k.height_px);
    for (int trial = 0; trial < 3; ++trial, ++seed) {
      INFO("seed " << seed);
      const DepthImage depth = trial == 0 ? scene.render(k, true, 0.03, seed) : test::random_depth(k, seed);
      NormalImage scalar_rows;
      for (const NormalsPath path : {NormalsPath::kScalar, NormalsPath::kAvx2, NormalsPath::kSimd}) {
        INFO("path " << static_cast<int>(path));
        const NormalImage full = estimate(k, path, 1, depth);
        const NormalImage rows = estimate(k, path, 2, depth);
        const RowCheck c = check_rows(full, rows);
        CHECK(c.point_diffs == 0);
        CHECK(c.even_diffs == 0);
        CHECK(c.odd_rule_breaks == 0);
        if (k.width_px >= 200) CHECK(c.odd_copied > 0);  // the rule was exercised
        if (path == NormalsPath::kScalar) {
          scalar_rows = rows;
        } else {
          CHECK(mask_mismatches(rows, scalar_rows) == 0);
        }
      }
    }
  }
}

TEST_CASE("normals: evaluate_every_nth_row outside [1, 2] is refused", "[normals][unit]") {
  const Intrinsics k = Intrinsics::kinect_default(64, 48);
  NormalsConfig config;
  for (const int n : {0, 3, -1}) {
    config.evaluate_every_nth_row = n;
    CHECK_THROWS_AS(NormalEstimator(config, k), std::invalid_argument);
  }
  config.evaluate_every_nth_row = 2;
  CHECK_NOTHROW(NormalEstimator(config, k));
}

}  // namespace travd
