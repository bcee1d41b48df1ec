// Normals stage per frame: scalar reference vs AVX2 path at 640x480 and
// 320x240 on the benchmarks' floor-and-box frame (bench/synthetic_scene.hpp)
// with Kinect-like noise (1.5 mm z^2) and 2 % holes. Run with
//   bench_normals --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
// and compare the medians.

#include <benchmark/benchmark.h>

#include <cstdint>

#include "normals/normals.hpp"
#include "synthetic_scene.hpp"

namespace {

using travd::NormalsPath;

void BM_Normals(benchmark::State& state) {
  const auto path = static_cast<NormalsPath>(state.range(0));
  const travd::bench::SensorNoise kinect_like{0.0015, 0.02};
  const travd::bench::SyntheticFrame frame = travd::bench::make_synthetic_frame(
      static_cast<int>(state.range(1)), static_cast<int>(state.range(2)), kinect_like);
  travd::NormalEstimator estimator(travd::NormalsConfig{}, frame.intrinsics, path);
  if (estimator.path() != path) {
    state.SkipWithError("AVX2/FMA not available on this CPU");
    return;
  }
  travd::NormalImage out;
  estimator.compute(frame.depth, out);  // sizes the output
  for (auto _ : state) {
    estimator.compute(frame.depth, out);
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
