// Depth odometry cost per frame on real Kinect v1 frames (TUM fr1_xyz, see
// README "Benchmarks"): the normals are computed beforehand, as the normals
// stage does, so only DepthOdometry::track() is timed. The frames are tracked
// in recorded order (a fresh odometry every pass), so keyframe changes and
// convergence are those of the real sequence. Skips when the data is absent.
// The arguments are odometry.normal_window_m in mm (0: the normals stage's
// normals; else the odometry computes its own at the pixels it reads) and
// odometry.normal_keep_stage_within_deg (90: own normals only where the
// stage has none).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "normals/normals.hpp"
#include "odometry/depth_odometry.hpp"

namespace {

constexpr std::size_t kFrames = 120;  // 4 s of the recording, ~140 MB of normal images

struct Recording {
  travd::Intrinsics intrinsics;
  std::vector<travd::NormalImage> frames;
  std::vector<double> timestamps_s;
};

const Recording* recording() {
  static const Recording* loaded = []() -> const Recording* {
    if (!std::filesystem::exists(std::string(TRAVD_TUM_FR1_XYZ_DIR) + "/depth.txt")) return nullptr;
    static Recording r;
    const travd::TumSequence sequence = travd::TumSequence::open(TRAVD_TUM_FR1_XYZ_DIR);
    r.intrinsics = sequence.intrinsics();
    travd::NormalEstimator normals(travd::NormalsConfig{}, r.intrinsics);
    travd::DepthImage depth;
    travd::TumSequence::LoadScratch raw;
    for (std::size_t i = 0; i < std::min(kFrames, sequence.size()); ++i) {
      sequence.load_depth(i, depth, raw);
      r.frames.emplace_back();
      normals.compute(depth, r.frames.back());
      r.timestamps_s.push_back(sequence.frame(i).timestamp_s);
    }
    return &r;
  }();
  return loaded;
}

void BM_OdometryTrackFr1Xyz(benchmark::State& state) {
  const Recording* r = recording();
  if (r == nullptr) {
    state.SkipWithError("TUM fr1_xyz not found at " TRAVD_TUM_FR1_XYZ_DIR " (set -DTRAVD_TUM_FR1_XYZ_DIR=...)");
    return;
  }
  travd::OdometryConfig config;
  config.normal_window_m = static_cast<double>(state.range(0)) / 1000.0;
  config.normal_keep_stage_within_deg = static_cast<double>(state.range(1));
  travd::DepthOdometry odometry(config, r->intrinsics);
  std::size_t i = 0;
  int iterations = 0;
  for (auto _ : state) {
    if (i == r->frames.size()) {
      i = 0;
      odometry.reset(travd::CameraToMap::Identity());
    }
    travd::OdometryInput input;
    input.timestamp_s = r->timestamps_s[i];
    const travd::OdometryResult result = odometry.track(r->frames[i++], input);
    iterations += result.iterations;
    benchmark::DoNotOptimize(result.camera_to_map);
  }
  state.counters["gn_steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_OdometryTrackFr1Xyz)
    ->Args({0, 0})
    ->Args({20, 0})
    ->Args({30, 0})
    ->Args({20, 90})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
