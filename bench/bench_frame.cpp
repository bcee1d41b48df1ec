// The whole frame (normals + grid + labels + fusion) and each stage alone, at
// 640x480 and 320x240, on one core. Compare with the paper's Fig. 4.
#include <benchmark/benchmark.h>

#include "pipeline/engine.hpp"
#include "synthetic_scene.hpp"

namespace {

const travd::bench::SyntheticFrame& frame(const benchmark::State& state) {
  static const travd::bench::SyntheticFrame vga = travd::bench::make_synthetic_frame(640, 480);
  static const travd::bench::SyntheticFrame qvga = travd::bench::make_synthetic_frame(320, 240);
  return state.range(0) == 640 ? vga : qvga;
}

void BM_WholeFrame(benchmark::State& state) {
  const auto& f = frame(state);
  travd::Engine engine(travd::EngineConfig{}, f.intrinsics);
  for (auto _ : state) {
    auto stats = engine.process(f.depth, f.camera_to_map);
    benchmark::DoNotOptimize(stats);
  }
}

void BM_StageNormals(benchmark::State& state) {
  const auto& f = frame(state);
  travd::NormalEstimator estimator(travd::NormalsConfig{}, f.intrinsics);
  travd::NormalImage out;
  for (auto _ : state) {
    estimator.compute(f.depth, out);
    benchmark::DoNotOptimize(out.normals.data());
  }
}

// Grid, labels and fusion: the paper's "traversability" column of Fig. 4.
void BM_StageTraversability(benchmark::State& state) {
  const auto& f = frame(state);
  travd::Engine engine(travd::EngineConfig{}, f.intrinsics);
  engine.process(f.depth, f.camera_to_map);
  const travd::NormalImage normals = engine.normals();
  travd::SparseGrid grid(travd::GridConfig{});
  grid.reserve(normals.points_m.size(), 300 * 300);
  travd::Labeller labeller(travd::LabelConfig{}, 0.04);
  travd::FrameLabels labels;
  travd::TraversabilityMap map(travd::FuseConfig{}, 0.04);
  // The image, as the label stage passes it, so the footprint skip runs as in the daemon.
  const travd::GridImage image{static_cast<std::size_t>(normals.width_px), f.intrinsics.fy_px};
  for (auto _ : state) {
    grid.build(normals.points_m, normals.normals, f.camera_to_map, image);
    labeller.label(grid, f.camera_to_map.translation(), labels);
    map.integrate(labels);
    benchmark::DoNotOptimize(labels.columns.data());
  }
}

void BM_StageLabel(benchmark::State& state) {
  const auto& f = frame(state);
  travd::Engine engine(travd::EngineConfig{}, f.intrinsics);
  engine.process(f.depth, f.camera_to_map);
  travd::Labeller labeller(travd::LabelConfig{}, 0.04);
  travd::FrameLabels labels;
  for (auto _ : state) {
    labeller.label(engine.grid(), f.camera_to_map.translation(), labels);
    benchmark::DoNotOptimize(labels.columns.data());
  }
}

void BM_StageFuse(benchmark::State& state) {
  const auto& f = frame(state);
  travd::Engine engine(travd::EngineConfig{}, f.intrinsics);
  engine.process(f.depth, f.camera_to_map);
  travd::TraversabilityMap map(travd::FuseConfig{}, 0.04);
  for (auto _ : state) {
    map.integrate(engine.labels());
    benchmark::DoNotOptimize(map.observed_cells());
  }
}

}  // namespace

#define TRAVD_RESOLUTIONS Args({640, 480})->Args({320, 240})->Unit(benchmark::kMillisecond)
BENCHMARK(BM_WholeFrame)->TRAVD_RESOLUTIONS;
BENCHMARK(BM_StageNormals)->TRAVD_RESOLUTIONS;
BENCHMARK(BM_StageTraversability)->TRAVD_RESOLUTIONS;
BENCHMARK(BM_StageLabel)->TRAVD_RESOLUTIONS;
BENCHMARK(BM_StageFuse)->TRAVD_RESOLUTIONS;
BENCHMARK_MAIN();
