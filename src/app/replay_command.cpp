#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "acquire/tum_sequence.hpp"
#include "app/commands.hpp"
#include "config/config.hpp"
#include "core/geometry.hpp"
#include "io/map_files.hpp"
#include "io/png.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {
namespace {

using Clock = std::chrono::steady_clock;

EngineConfig engine_config(const TravdConfig& config) {
  return EngineConfig{config.normals, config.grid, config.label, config.fuse};
}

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
  const TumSequence sequence = TumSequence::open(options.sequence_dir, config.replay.max_time_difference_s);
  if (!sequence.has_poses() && !sequence.has_accelerometer()) {
    throw InputError(options.sequence_dir,
                     "neither groundtruth.txt nor accelerometer.txt: cannot align the map with gravity");
  }
  std::filesystem::create_directories(options.out_dir);
  const std::filesystem::path labels_dir = std::filesystem::path(options.out_dir) / "labels";
  if (options.frame_labels) std::filesystem::create_directories(labels_dir);

  Engine engine(engine_config(config), sequence.intrinsics());
  DepthImage depth;
  Gray16Image scratch;
  std::vector<std::uint8_t> rgb;

  const std::size_t total =
      options.max_frames > 0 ? std::min(options.max_frames, sequence.size()) : sequence.size();
  Progress progress(total, !options.quiet);
  std::size_t processed = 0, bad_frames = 0, gravity_warnings = 0;
  double worst_gravity_deg = 0.0;
  for (std::size_t i = 0; i < total; ++i) {
    const TumFrame& frame = sequence.frame(i);
    try {
      CameraToMap camera_to_map;
      if (sequence.has_poses()) {
        if (!frame.camera_to_world) {
          throw InputError(options.sequence_dir + "/depth.txt", frame.depth_txt_line,
                           "frame at t=" + std::to_string(frame.timestamp_s) +
                               " has no ground-truth pose within " +
                               std::to_string(config.replay.max_time_difference_s) + " s");
        }
        camera_to_map = *frame.camera_to_world;
        if (frame.gravity_cam) {
          const double deg = gravity_disagreement_deg(camera_to_map, *frame.gravity_cam);
          worst_gravity_deg = std::max(worst_gravity_deg, deg);
          if (deg > config.replay.max_gravity_disagreement_deg && gravity_warnings++ < 3) {
            std::fprintf(stderr,
                         "travd: warning: %s/depth.txt:%d: accelerometer disagrees with the pose's vertical by "
                         "%.1f deg (limit %.1f)\n",
                         options.sequence_dir.c_str(), frame.depth_txt_line, deg,
                         config.replay.max_gravity_disagreement_deg);
          }
        }
      } else {
        const auto aligned = frame.gravity_cam ? camera_to_map_from_gravity(*frame.gravity_cam) : std::nullopt;
        if (!aligned) {
          throw InputError(options.sequence_dir + "/depth.txt", frame.depth_txt_line,
                           "frame has no usable accelerometer sample to align it with gravity");
        }
        camera_to_map = *aligned;
      }
      sequence.load_depth(i, depth, scratch);
      engine.process(depth, camera_to_map);
      ++processed;
      if (options.frame_labels) {
        render_frame_labels(engine, camera_to_map, rgb);
        char name[32];
        std::snprintf(name, sizeof name, "%06zu.png", i);
        write_png_rgb8((labels_dir / name).string(), depth.width_px, depth.height_px, rgb.data());
      }
    } catch (const InputError& e) {
      // A bad frame costs that frame, not the map built so far.
      ++bad_frames;
      std::fprintf(stderr, "travd: frame %zu skipped: %s\n", i, e.what());
    }
    progress.tick(i + 1);
  }
  progress.finish();
  if (gravity_warnings > 3) {
    std::fprintf(stderr, "travd: warning: %zu frames in all with accelerometer/pose disagreement > %.1f deg\n",
                 gravity_warnings, config.replay.max_gravity_disagreement_deg);
  }

  const MapRaster raster = rasterize(engine.map());
  write_map(raster, options.out_dir, "map");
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
  return bad_frames > 0 ? 3 : 0;
}

}  // namespace travd::app
