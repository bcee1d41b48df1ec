// Normals stage per frame: scalar reference vs AVX2 path at 640x480 and
// 320x240 on a synthetic floor-and-box view. Run with
//   bench_normals --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
// and compare the medians.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "normals/normals.hpp"

namespace {

using travd::DepthImage;
using travd::Intrinsics;
using travd::NormalsPath;

// Camera 0.6 m above the floor, pitched down 20 deg, a 0.25 m box 1.8 m ahead,
// a wall at 4 m; Kinect-like noise (1.5 mm z^2) and 2 % holes.
DepthImage floor_and_box(const Intrinsics& k) {
  const double pitch = 20.0 * M_PI / 180.0;
  Eigen::Matrix3d level;  // camera x right, y down, z forward in world x fwd, y left, z up
  level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d world_from_cam = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * level;
  const Eigen::Vector3d origin(0.0, 0.0, 0.6);
  const Eigen::Vector3d box_min(1.6, -0.5, 0.0);
  const Eigen::Vector3d box_max(2.1, 0.2, 0.25);
  std::mt19937 rng(3);
  const auto uniform = [&rng] { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };

  DepthImage depth;
  depth.resize(k.width_px, k.height_px);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3d d = world_from_cam * Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
      double t = std::numeric_limits<double>::infinity();
      if (d.z() < 0.0) t = std::min(t, -origin.z() / d.z());
      if (d.x() > 0.0) t = std::min(t, (4.0 - origin.x()) / d.x());
      double t0 = 0.0;
      double t1 = std::numeric_limits<double>::infinity();
      for (int i = 0; i < 3; ++i) {
        double a = (box_min[i] - origin[i]) / d[i];
        double b = (box_max[i] - origin[i]) / d[i];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
      }
      if (t0 <= t1) t = std::min(t, t0);
      double z = std::isfinite(t) ? t : 0.0;
      z += 0.0015 * z * z * std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * M_PI * uniform());
      if (uniform() < 0.02) z = 0.0;
      depth.depth_m[static_cast<std::size_t>(v * k.width_px + u)] = static_cast<float>(z);
    }
  }
  return depth;
}

void BM_Normals(benchmark::State& state) {
  const auto path = static_cast<NormalsPath>(state.range(0));
  const Intrinsics k = Intrinsics::kinect_default(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  const DepthImage depth = floor_and_box(k);
  travd::NormalEstimator estimator(travd::NormalsConfig{}, k, path);
  if (estimator.path() != path) {
    state.SkipWithError("AVX2/FMA not available on this CPU");
    return;
  }
  travd::NormalImage out;
  estimator.compute(depth, out);  // sizes the output
  for (auto _ : state) {
    estimator.compute(depth, out);
    benchmark::DoNotOptimize(out.normals.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(path == NormalsPath::kScalar ? "scalar" : "simd");
  state.SetItemsProcessed(state.iterations() * state.range(1) * state.range(2));
}

constexpr auto kScalar = static_cast<std::int64_t>(NormalsPath::kScalar);
constexpr auto kSimd = static_cast<std::int64_t>(NormalsPath::kSimd);

BENCHMARK(BM_Normals)
    ->ArgNames({"path", "w", "h"})
    ->Args({kScalar, 640, 480})
    ->Args({kSimd, 640, 480})
    ->Args({kScalar, 320, 240})
    ->Args({kSimd, 320, 240})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
