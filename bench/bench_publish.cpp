// The map outputs' per-frame cost: summarising the published window (one tile
// look-up per run of cells, fuse/cell_summary.hpp summarize_window), the shm
// writer's publish and the UDP encoder, against the per-cell look-up they used
// before (summarize(map, map.find(ix, iy)) for every cell), the baseline
// measured in the same run. The map: a 12 m x 12 m area fused from random
// labels, so the 200 x 200 default window (8 m x 8 m) is mostly observed, as
// it is behind a driving robot, with gaps, and the window crosses tiles.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "fuse/cell_summary.hpp"
#include "shm/shm_map.hpp"
#include "udp/map_wire.hpp"

namespace {

constexpr int kWindowCells = 200;
constexpr std::int32_t kMinIx = -110, kMinIy = -93;  // not on a tile edge

const travd::TraversabilityMap& driven_map() {
  static const travd::TraversabilityMap map = [] {
    travd::TraversabilityMap m(travd::FuseConfig{}, 0.04);
    m.reserve_tiles(64);
    // Each cell of the area seen by 1-40 frames at random ranges, its label
    // consistent (a fifth of the cells obstacles) but for 10 % of the votes:
    // most cells settle at a clamp, as behind a driving robot, some do not.
    std::mt19937 random(3);
    std::uniform_int_distribution<int> frames(1, 40);
    std::uniform_real_distribution<double> range_m(0.5, 4.0);
    std::uniform_real_distribution<float> height_m(-0.1f, 0.1f);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (std::int32_t iy = -150; iy < 150; ++iy) {
      for (std::int32_t ix = -150; ix < 150; ++ix) {
        if (unit(random) < 0.1) continue;  // a gap
        const bool obstacle = unit(random) < 0.2;
        const float height = height_m(random);
        for (int f = frames(random); f > 0; --f) {
          const bool vote = unit(random) < 0.1 ? !obstacle : obstacle;
          m.update(ix, iy, vote ? travd::Traversability::kNonTraversable : travd::Traversability::kTraversable,
                   range_m(random), height);
        }
      }
    }
    return m;
  }();
  return map;
}

void BM_window_per_cell_find(benchmark::State& state) {
  const auto& map = driven_map();
  std::vector<travd::CellSummary> out(kWindowCells * kWindowCells);
  for (auto _ : state) {
    travd::CellSummarizer summarize;
    std::size_t k = 0;
    for (int row = 0; row < kWindowCells; ++row) {
      for (int column = 0; column < kWindowCells; ++column) {
        out[k++] = summarize(map, map.find(kMinIx + column, kMinIy + row));
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_window_per_cell_find)->Unit(benchmark::kMicrosecond);

void BM_window_summarize(benchmark::State& state) {
  const auto& map = driven_map();
  std::vector<travd::CellSummary> out(kWindowCells * kWindowCells);
  for (auto _ : state) {
    travd::summarize_window(map, kMinIx, kMinIy, kWindowCells, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_window_summarize)->Unit(benchmark::kMicrosecond);

void BM_shm_publish(benchmark::State& state) {
  const auto& map = driven_map();
  travd::ShmMapWriter writer("/travd_bench_publish_" + std::to_string(::getpid()), kWindowCells, kWindowCells);
  const travd::RobotPose pose;
  for (auto _ : state) writer.publish(map, 0.3, -0.2, pose, 1, 0);
}
BENCHMARK(BM_shm_publish)->Unit(benchmark::kMicrosecond);

void BM_udp_encode(benchmark::State& state) {
  const auto& map = driven_map();
  travd::udp::MapDatagramEncoder encoder(kWindowCells, kWindowCells, 1);
  travd::udp::MapDatagramEncoder::Update update;
  update.window_centre_m = {0.3, -0.2};
  for (auto _ : state) {
    ++update.map_sequence;
    encoder.encode(map, update);
    benchmark::DoNotOptimize(encoder.datagram(0).data());
  }
}
BENCHMARK(BM_udp_encode)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
