// NormalsConfig::evaluate_every_nth_row / _column = 2: only even rows' (and
// columns') windows are evaluated. Checked on every path (scalar, the AVX2
// build, kSimd) against the full evaluation of the same path: points
// everywhere and the evaluated pixels' normals bit for bit; any other pixel's
// normal is its neighbour's (above on a skipped row, else left), turned
// towards the camera for its own point, where both pixels hold depth and that
// normal is valid, else NaN; the scalar and SIMD paths give the same mask.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"

namespace travd {
namespace {

NormalImage estimate(const Intrinsics& k, NormalsPath path, int nth_row, int nth_column, const DepthImage& depth) {
  NormalsConfig config;
  config.evaluate_every_nth_row = nth_row;
  config.evaluate_every_nth_column = nth_column;
  NormalEstimator estimator(config, k, path);
  NormalImage out;
  estimator.compute(depth, out);
  return out;
}

bool same_bits(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct RowCheck {
  std::size_t point_diffs = 0;      // any pixel: point differs from the full evaluation
  std::size_t evaluated_diffs = 0;  // evaluated pixels: normal differs from the full evaluation
  std::size_t rule_breaks = 0;      // other pixels: normal is not the rule's
  std::size_t copied = 0;           // other pixels: valid normals (the rule copied one)
};

RowCheck check_rows(const NormalImage& full, const NormalImage& rows, int nth_row, int nth_column) {
  RowCheck c;
  const int w = full.width_px;
  for (int v = 0; v < full.height_px; ++v) {
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v * w + u);
      if (!same_bits(full.points_m[i], rows.points_m[i])) ++c.point_diffs;
      const bool skipped_row = v % nth_row != 0;
      if (!skipped_row && u % nth_column == 0) {
        if (!same_bits(full.normals[i], rows.normals[i])) ++c.evaluated_diffs;
        continue;
      }
      const Eigen::Vector3f& n = rows.normals[i];
      const Eigen::Vector3f& above = rows.normals[skipped_row ? i - static_cast<std::size_t>(w) : i - 1];
      const Eigen::Vector3f& p = rows.points_m[i];
      const bool copies = std::isfinite(p.z()) && std::isfinite(above.x());
      if (!copies) {
        if (!std::isnan(n.x()) || !std::isnan(n.y()) || !std::isnan(n.z())) ++c.rule_breaks;
        continue;
      }
      ++c.copied;
      const bool same = same_bits(n, above);
      const bool flipped = same_bits(n, Eigen::Vector3f(-above));
      // The sign test: n . p <= 0 (to float rounding), and a flip only where it was needed.
      const double tolerance = 1e-6 * p.cast<double>().norm();
      const double dot = n.cast<double>().dot(p.cast<double>());
      const double dot_above = above.cast<double>().dot(p.cast<double>());
      if (!(same || flipped) || dot > tolerance || (flipped && dot_above < -tolerance)) {
        ++c.rule_breaks;
      }
    }
  }
  return c;
}

}  // namespace

TEST_CASE("normals: evaluated rows / columns equal the full evaluation there, the others copy a neighbour",
          "[normals][unit]") {
  const test::FloorBoxScene scene;
  unsigned seed = 11;
  for (const Intrinsics& k : {Intrinsics::kinect_default(640, 480), Intrinsics::kinect_default(203, 157),
                              Intrinsics::kinect_default(8, 31)}) {
    INFO(k.width_px << "x" << k.height_px);
    for (int trial = 0; trial < 3; ++trial, ++seed) {
      INFO("seed " << seed);
      const DepthImage depth = trial == 0 ? scene.render(k, true, 0.03, seed) : test::random_depth(k, seed);
      for (const auto& [nth_row, nth_column] : {std::pair{2, 1}, std::pair{1, 2}, std::pair{2, 2}}) {
        INFO("every " << nth_row << ". row, " << nth_column << ". column");
        NormalImage scalar_rows;
        for (const NormalsPath path : {NormalsPath::kScalar, NormalsPath::kAvx2, NormalsPath::kSimd}) {
          INFO("path " << static_cast<int>(path));
          const NormalImage full = estimate(k, path, 1, 1, depth);
          const NormalImage rows = estimate(k, path, nth_row, nth_column, depth);
          const RowCheck c = check_rows(full, rows, nth_row, nth_column);
          CHECK(c.point_diffs == 0);
          CHECK(c.evaluated_diffs == 0);
          CHECK(c.rule_breaks == 0);
          if (k.width_px >= 200) CHECK(c.copied > 0);  // the rule was exercised
          if (path == NormalsPath::kScalar) {
            scalar_rows = rows;
          } else {
            CHECK(test::mask_mismatches(rows, scalar_rows) == 0);
          }
        }
      }
    }
  }
}

TEST_CASE("normals: evaluate_every_nth_row / _column outside [1, 2] is refused", "[normals][unit]") {
  const Intrinsics k = Intrinsics::kinect_default(64, 48);
  for (const int n : {0, 3, -1}) {
    NormalsConfig rows;
    rows.evaluate_every_nth_row = n;
    CHECK_THROWS_AS(NormalEstimator(rows, k), std::invalid_argument);
    NormalsConfig columns;
    columns.evaluate_every_nth_column = n;
    CHECK_THROWS_AS(NormalEstimator(columns, k), std::invalid_argument);
  }
  NormalsConfig both;
  both.evaluate_every_nth_row = 2;
  both.evaluate_every_nth_column = 2;
  CHECK_NOTHROW(NormalEstimator(both, k));
}

}  // namespace travd
