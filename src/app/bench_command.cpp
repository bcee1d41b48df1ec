// travd bench: how fast is the per-frame method on this frame, on this machine?
//
// Runs the engine's own steps (Engine::compute_normals, then
// Engine::label_and_fuse with an observer that stamps the time as each of
// grid, rules, labels and fusion finishes: pipeline/frame_steps.hpp), so what
// is timed is what `travd replay` and the daemon run. The frame is processed
// a few times first (warm caches, the map's tiles allocated), then `repeat`
// times; every figure is the median over those. The whole frame is timed per
// iteration from the start of the normals to the end of fusion.
//
// Odometry: the depth odometry registering the frame against itself (a
// keyframe taken from the frame) from a starting guess 2 cm and 1 degree off,
// as a frame 1/30 s later would arrive; only that track() is timed, not the
// keyframe it registers against. Same normals, so the figure adds to
// frame_ms as it does in the daemon's label stage.
#include <array>
#include <cstdio>

#include "app/commands.hpp"
#include "app/timing.hpp"
#include "config/config.hpp"
#include "core/angles.hpp"
#include "core/error.hpp"
#include "odometry/depth_odometry.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {
namespace {

constexpr std::size_t kWarmupFrames = 3;
constexpr std::size_t kSteps = 4;  // FrameStep::kGrid .. kFuse

class StepClock final : public FrameStepObserver {
 public:
  void step_done(FrameStep step) override { at[static_cast<std::size_t>(step)] = Clock::now(); }
  std::array<Clock::time_point, kSteps> at{};
};

// The guess the frame is registered from: p_keyframe = motion * p_current.
Eigen::Isometry3d bench_motion() {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(radians_from_degrees(1.0), Eigen::Vector3d::UnitY()).toRotationMatrix();
  motion.translation() = Eigen::Vector3d(0.02, 0.0, 0.0);
  return motion;
}

}  // namespace

int run_bench(const BenchOptions& options) {
  if (options.repeat == 0) throw InputError("--repeat", "must be at least 1");
  const TravdConfig config =
      options.frame.config_path.empty() ? TravdConfig{} : load_config(options.frame.config_path);
  const SingleFrame frame = load_single_frame(options.frame);
  Engine engine(engine_config(config), frame.intrinsics);
  DepthOdometry odometry(config.odometry, frame.intrinsics);

  std::array<std::vector<double>, kSteps> step_ms;
  std::vector<double> normals_ms, frame_ms, odometry_ms;
  FrameStats stats;
  OdometryResult tracked;
  for (std::size_t i = 0; i < kWarmupFrames + options.repeat; ++i) {
    StepClock clock;
    const Clock::time_point start = Clock::now();
    const NormalImage& normals = engine.compute_normals(frame.depth);
    const Clock::time_point normals_done = Clock::now();
    stats = engine.label_and_fuse(frame.camera_to_map, &clock);

    odometry.reset(frame.camera_to_map);
    OdometryInput input;
    input.gravity_cam = frame.gravity_cam;
    (void)odometry.track(normals, input);  // the keyframe
    input.timestamp_s = 1.0 / 30.0;
    input.prior_motion = bench_motion();
    const Clock::time_point odometry_start = Clock::now();
    tracked = odometry.track(normals, input);
    const double odometry_elapsed = ms_since(odometry_start);
    if (i < kWarmupFrames) continue;

    normals_ms.push_back(ms_between(start, normals_done));
    Clock::time_point previous = normals_done;
    for (std::size_t s = 0; s < kSteps; ++s) {
      step_ms[s].push_back(ms_between(previous, clock.at[s]));
      previous = clock.at[s];
    }
    frame_ms.push_back(ms_between(start, clock.at[kSteps - 1]));
    odometry_ms.push_back(odometry_elapsed);
  }

  const double normals = median(normals_ms), grid = median(step_ms[0]), rules = median(step_ms[1]);
  const double label = median(step_ms[2]), fuse = median(step_ms[3]), whole = median(frame_ms);
  const double odom = median(odometry_ms);
  std::printf("%s: %dx%d, %zu points, %zu normals, %zu columns (%zu non-traversable); normals path %s; "
              "median of %zu runs after %zu warm-up\n",
              options.frame.depth_png.c_str(), frame.depth.width_px, frame.depth.height_px, stats.valid_points,
              stats.valid_normals, stats.columns, stats.non_traversable_columns,
              engine.normals_kernel_name(), options.repeat, kWarmupFrames);
  std::printf("  %-50s %9s\n", "stage", "ms");
  std::printf("  %-50s %9.3f\n", "normals (depth -> points, normals)", normals);
  std::printf("  %-50s %9.3f\n", "grid (sparse 4 cm cells)", grid);
  std::printf("  %-50s %9.3f\n", "rules (drop edges, truncated columns)", rules);
  std::printf("  %-50s %9.3f\n", "labels (height, step, slope)", label);
  std::printf("  %-50s %9.3f\n", "fusion (Bayes map)", fuse);
  std::printf("  %-50s %9.3f  (%.0f frames/s)\n", "whole frame", whole, whole > 0.0 ? 1000.0 / whole : 0.0);
  std::printf("  %-50s %9.3f  (%d Gauss-Newton steps, %s)\n", "odometry (frame against itself, 2 cm / 1 deg off)",
              odom, tracked.iterations, to_string(tracked.status));
  std::printf("  %-50s %9.3f\n", "whole frame + odometry", whole + odom);
  std::printf("bench: normals_ms=%.3f grid_ms=%.3f rules_ms=%.3f label_ms=%.3f fuse_ms=%.3f odometry_ms=%.3f "
              "frame_ms=%.3f\n",
              normals, grid, rules, label, fuse, odom, whole);
  return 0;
}

}  // namespace travd::app
