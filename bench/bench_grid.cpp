// Sparse grid: travd's hashed cells and counting-sorted columns against the paper's structure
// (std::unordered_map of x-y key to std::map of z key), same points, same
// per-cell mean point and mean normal.
#include <benchmark/benchmark.h>

#include <map>
#include <unordered_map>

#include "grid/sparse_grid.hpp"
#include "normals/normals.hpp"
#include "synthetic_scene.hpp"

namespace {

struct Frame {
  travd::bench::SyntheticFrame synthetic;
  travd::NormalImage normals;
};

const Frame& frame(int width, int height) {
  static std::map<int, Frame> cache;
  auto it = cache.find(width);
  if (it == cache.end()) {
    Frame f{travd::bench::make_synthetic_frame(width, height), {}};
    travd::NormalEstimator estimator(travd::NormalsConfig{}, f.synthetic.intrinsics);
    estimator.compute(f.synthetic.depth, f.normals);
    it = cache.emplace(width, std::move(f)).first;
  }
  return it->second;
}

void BM_GridTravd(benchmark::State& state) {
  const Frame& f = frame(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  travd::SparseGrid grid(travd::GridConfig{0.04});
  grid.reserve(f.normals.points_m.size(), 300 * 300);
  for (auto _ : state) {
    grid.build(f.normals.points_m, f.normals.normals, f.synthetic.camera_to_map);
    benchmark::DoNotOptimize(grid.cells().data());
  }
  state.counters["cells"] = static_cast<double>(grid.cells().size());
}

// The same points as the label stage builds them: with the image, so odd
// rows' points are left out where a cell spans >= 4 rows (the footprint skip,
// grid.skip_odd_rows_min_rows_per_cell); BM_GridTravd keeps every point, like
// the paper's structure below.
void BM_GridTravdFootprintSkip(benchmark::State& state) {
  const Frame& f = frame(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  travd::SparseGrid grid(travd::GridConfig{0.04});
  grid.reserve(f.normals.points_m.size(), 300 * 300);
  const travd::GridImage image{static_cast<std::size_t>(f.normals.width_px), f.synthetic.intrinsics.fy_px};
  for (auto _ : state) {
    grid.build(f.normals.points_m, f.normals.normals, f.synthetic.camera_to_map, image);
    benchmark::DoNotOptimize(grid.cells().data());
  }
  state.counters["cells"] = static_cast<double>(grid.cells().size());
}

// The paper's structure, as described in III-C.
struct PaperCell {
  Eigen::Vector3f point_sum = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal_sum = Eigen::Vector3f::Zero();
  std::uint32_t points = 0, normals = 0;
};
using PaperGrid = std::unordered_map<std::uint32_t, std::map<std::int32_t, PaperCell>>;

void BM_GridPaperUnorderedMapOfMap(benchmark::State& state) {
  const Frame& f = frame(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const Eigen::Matrix3f r = f.synthetic.camera_to_map.rotation().cast<float>();
  const Eigen::Vector3f t = f.synthetic.camera_to_map.translation().cast<float>();
  std::size_t cells = 0;
  for (auto _ : state) {
    PaperGrid grid;
    for (std::size_t i = 0; i < f.normals.points_m.size(); ++i) {
      if (!f.normals.points_m[i].allFinite()) continue;
      const Eigen::Vector3f p = r * f.normals.points_m[i] + t;
      const auto ix = static_cast<std::int32_t>(std::floor(p.x() / 0.04f));
      const auto iy = static_cast<std::int32_t>(std::floor(p.y() / 0.04f));
      const auto iz = static_cast<std::int32_t>(std::floor(p.z() / 0.04f));
      const std::uint32_t key = (static_cast<std::uint32_t>(ix) << 16) ^ (static_cast<std::uint32_t>(iy) & 0xffffu);
      PaperCell& cell = grid[key][iz];
      cell.point_sum += p;
      ++cell.points;
      if (f.normals.normals[i].allFinite()) {
        cell.normal_sum += r * f.normals.normals[i];
        ++cell.normals;
      }
    }
    cells = 0;
    for (auto& [key, column] : grid) cells += column.size();
    benchmark::DoNotOptimize(cells);
  }
  state.counters["cells"] = static_cast<double>(cells);
}

}  // namespace

BENCHMARK(BM_GridTravd)->Args({640, 480})->Args({320, 240})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GridTravdFootprintSkip)->Args({640, 480})->Args({320, 240})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GridPaperUnorderedMapOfMap)->Args({640, 480})->Args({320, 240})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
