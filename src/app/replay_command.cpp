#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "acquire/tum_sequence.hpp"
#include "app/commands.hpp"
#include "config/config.hpp"
#include "core/error.hpp"
#include "core/geometry.hpp"
#include "eval/tum_trajectory.hpp"
#include "io/height_png.hpp"
#include "io/map_files.hpp"
#include "io/png.hpp"
#include "app/sequence_odometry.hpp"
#include "app/sequence_replay.hpp"
#include "app/frame_pictures.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {
namespace {

using Clock = std::chrono::steady_clock;

// Prints a line per second on a terminal (overwriting), every 10 s otherwise,
// so long sequences show they are alive without flooding a log.
class Progress {
 public:
  Progress(std::size_t total, bool enabled)
      : total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0), start_(Clock::now()), last_(start_) {}
  void tick(std::size_t done) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < (tty_ ? std::chrono::seconds(1) : std::chrono::seconds(10))) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    std::fprintf(stderr, "%sreplay: frame %zu/%zu, %.1f frames/s%s", tty_ ? "\r" : "", done, total_,
                 static_cast<double>(done) / s, tty_ ? "" : "\n");
  }
  void finish() const {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }
  [[nodiscard]] double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  std::size_t total_;
  bool enabled_, tty_;
  Clock::time_point start_, last_;
};

}  // namespace

int run_replay(const ReplayOptions& options) {
  const TravdConfig config = options.config_path.empty() ? TravdConfig{} : load_config(options.config_path);
  ReplayPoseOptions pose_options;
  pose_options.source = options.pose == "icp" ? ReplayPose::kIcp : ReplayPose::kSequence;
  if (!options.odometry_prior_path.empty()) {
    if (pose_options.source != ReplayPose::kIcp) throw InputError("--odometry", "needs --pose icp");
    pose_options.odometry_prior = read_tum_trajectory(options.odometry_prior_path);
  }
  const TumSequence sequence = TumSequence::open(options.sequence_dir, config.replay.max_time_difference_s);
  std::filesystem::create_directories(options.out_dir);
  const std::filesystem::path labels_dir = std::filesystem::path(options.out_dir) / "labels";
  if (options.frame_labels) std::filesystem::create_directories(labels_dir);
  if (!options.frames_out_dir.empty()) std::filesystem::create_directories(options.frames_out_dir);
  std::vector<std::array<double, 2>> path_m;  // the camera's positions so far, for the pictures

  Engine engine(engine_config(config), sequence.intrinsics());
  std::vector<std::uint8_t> rgb;
  const std::size_t total =
      options.max_frames > 0 ? std::min(options.max_frames, sequence.size()) : sequence.size();
  Progress progress(total, !options.quiet);
  const SequenceReplayResult result =
      replay_sequence(sequence, config, engine, total, [&](std::size_t i, const Engine& e, const CameraToMap& pose) {
        char name[32];
        std::snprintf(name, sizeof name, "%06zu.png", i);
        if (options.frame_labels) {
          render_frame_labels(e, pose, rgb);
          write_png_rgb8((labels_dir / name).string(), e.intrinsics().width_px, e.intrinsics().height_px,
                         rgb.data());
        }
        path_m.push_back({pose.translation().x(), pose.translation().y()});
        if (!options.frames_out_dir.empty()) {
          const RgbImage picture = frame_picture(e, pose, path_m);
          write_png_rgb8((std::filesystem::path(options.frames_out_dir) / name).string(), picture.width_px,
                         picture.height_px, picture.rgb.data());
        }
        progress.tick(i + 1);
      },
      pose_options);
  progress.finish();
  const std::size_t processed = result.processed, bad_frames = result.bad_frames;
  const double worst_gravity_deg = result.worst_gravity_deg;

  const std::string trajectory_path = (std::filesystem::path(options.out_dir) / "trajectory.txt").string();
  write_tum_trajectory(trajectory_path, result.trajectory,
                       "travd replay " + options.sequence_dir + " --pose " + options.pose +
                           ": the camera pose of every fused frame\ntimestamp tx ty tz qx qy qz qw");

  const MapRaster raster = rasterize(engine.map());
  MapOverlay overlay;
  overlay.path_m = std::move(path_m);
  if (!result.trajectory.empty()) overlay.robot = planar_pose_of(result.trajectory.back().pose);
  write_map(raster, options.out_dir, "map", overlay);
  const std::string height_png = (std::filesystem::path(options.out_dir) / "map_height.png").string();
  const HeightRange heights = write_height_png(raster, height_png);
  std::size_t traversable = 0, non_traversable = 0, unknown = 0;
  for (std::uint8_t s : raster.state) {
    traversable += s == static_cast<std::uint8_t>(CellState::kTraversable);
    non_traversable += s == static_cast<std::uint8_t>(CellState::kNonTraversable);
    unknown += s == static_cast<std::uint8_t>(CellState::kUnknown);
  }
  const double seconds = progress.elapsed_s();
  std::printf(
      "replay: %zu frames (%zu bad) in %.1f s, %.1f frames/s; map %dx%d cells of %.0f mm: %zu traversable, %zu "
      "non-traversable, %zu unknown; worst gravity disagreement %.2f deg; wrote %s/map.{yaml,pgm,png}\n",
      processed, bad_frames, seconds, static_cast<double>(processed) / std::max(seconds, 1e-9), raster.width_px,
      raster.height_px, raster.resolution_m * 1000.0, traversable, non_traversable, unknown, worst_gravity_deg,
      options.out_dir.c_str());
  if (!heights.empty) {
    std::printf("heights: fused %.3f .. %.3f m (blue .. red); wrote %s\n", static_cast<double>(heights.lowest_m),
                static_cast<double>(heights.highest_m), height_png.c_str());
  }
  if (pose_options.source == ReplayPose::kIcp) {
    std::printf("odometry: %zu keyframes, %zu frames lost (not fused); wrote %s\n", result.odometry_keyframes,
                result.odometry_lost, trajectory_path.c_str());
    print_flagged(result.odometry_flagged);
  }
  return bad_frames > 0 ? 3 : 0;
}

}  // namespace travd::app
