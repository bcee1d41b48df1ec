// The travd command-line subcommands. Each returns the process exit status:
// 0 success, 1 a threshold or check failed, 2 bad input or usage (the error
// names the file and line, key or frame), 3 completed but some frames were bad.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace travd::app {

struct ReplayOptions {
  std::string sequence_dir;
  std::string out_dir;
  std::string config_path;  // empty: built-in defaults
  bool frame_labels = false;
  std::string frames_out_dir;  // --frames-out: a labels + map picture per frame, empty: none
  bool quiet = false;
  std::size_t max_frames = 0;  // 0: all
  std::string pose = "sequence";  // "sequence" (ground truth / accelerometer) or "icp" (travd's depth odometry)
  std::string odometry_prior_path;  // --odometry: TUM camera trajectory as the icp motion prior
};
int run_replay(const ReplayOptions& options);

// What `label` and `bench` take about their one depth image.
struct FrameOptions {
  std::string depth_png;
  std::string gravity;     // "gx,gy,gz", camera optical frame, pointing down
  std::string intrinsics;  // "fx,fy,cx,cy" or empty
  std::optional<double> depth_units_per_m;
  std::string config_path;
};

struct LabelOptions {
  FrameOptions frame;
  std::string out_png;
};
int run_label(const LabelOptions& options);

struct BenchOptions {
  FrameOptions frame;
  std::size_t repeat = 30;
};
// Times each step of the per-frame method and the whole frame on one depth
// image (warm, median of `repeat`), and the depth odometry on it.
int run_bench(const BenchOptions& options);

// One depth image as FrameOptions describe it: the gravity-aligned pose from
// --gravity, the intrinsics (Kinect defaults for
// its size unless given), the depth in metres. Throws InputError naming the
// option or the file.
struct SingleFrame {
  DepthImage depth;
  Intrinsics intrinsics;
  Eigen::Vector3d gravity_cam = Eigen::Vector3d::Zero();
  CameraToMap camera_to_map = CameraToMap::Identity();
};
SingleFrame load_single_frame(const FrameOptions& options);

struct ScoreOptions {
  std::string estimate_yaml;
  std::string truth_yaml;
  std::optional<double> max_wrong_pct;
  std::optional<double> max_false_traversable_pct;              // of all evaluated cells
  std::optional<double> max_false_traversable_of_obstacles_pct;  // of the truly non-traversable cells
};
int run_score(const ScoreOptions& options);

struct OdometryOptions {
  std::string sequence_dir;
  std::string out_path;     // TUM trajectory written here
  std::string config_path;  // empty: built-in defaults (normals, replay.max_time_difference_s)
  std::string intrinsics;   // "fx,fy,cx,cy" or empty: the sequence's
  std::optional<double> depth_units_per_m;
  std::string prior_path;   // TUM camera trajectory used as the motion prior, or empty
  std::string score_path;   // score this trajectory against the ground truth instead of running
  std::size_t max_frames = 0;  // 0: all
};
int run_odometry(const OdometryOptions& options);

struct RunOptions {
  std::string config_path;
};
// The daemon: runs until SIGTERM, SIGINT or SIGHUP (exit 0); start-up errors
// throw. Signals (README, *systemd*): SIGTERM / SIGINT / SIGHUP stop it
// cleanly (there is no config reload: a new config takes a restart);
// SIGUSR1 writes the current status line to stderr; SIGUSR2 is ignored.
int run_daemon(const RunOptions& options);

// Blocks the signals run_daemon takes synchronously (above) in the calling
// thread, so that one arriving at any moment of start-up stays pending until
// run_daemon takes it instead of killing the process by its default action.
// main() calls it first of all (threads inherit the mask), and
// unblock_daemon_signals() when the subcommand is not `run`, so that the
// other subcommands die by SIGTERM as usual.
void block_daemon_signals();
void unblock_daemon_signals();

// Parses "a,b,c" into exactly n finite numbers; throws InputError naming what.
std::vector<double> parse_number_list(const std::string& text, std::size_t n, const std::string& what);

}  // namespace travd::app
