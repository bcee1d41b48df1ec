// travd: traversability analysis for a depth camera (see README.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "app/commands.hpp"
#include "config/config.hpp"
#include "core/error.hpp"
#include "travd_version.h"

int main(int argc, char** argv) {
  // First of all: a SIGTERM in the first milliseconds of `travd run` (while
  // the config loads, the sensors open) must stop it cleanly, not kill it.
  travd::app::block_daemon_signals();
  CLI::App cli{"travd: which ground in front of the robot is safe to drive on"};
  cli.require_subcommand(1);
  cli.set_version_flag("--version", std::string("travd ") + TRAVD_VERSION_FULL);

  travd::app::RunOptions run;
  auto* run_cmd = cli.add_subcommand("run", "Run the daemon: depth camera -> traversability map on shm, UDP, status");
  run_cmd->add_option("--config", run.config_path, "TOML config (see config/robot.toml)")->required();

  std::string check_path;
  bool print_effective = false;
  auto* check_cmd = cli.add_subcommand("check-config", "Load a config strictly and report the first problem (exit 2)");
  check_cmd->add_option("--config", check_path, "TOML config")->required();
  check_cmd->add_flag("--print", print_effective, "Print the effective configuration, every key commented");

  travd::app::ReplayOptions replay;
  auto* replay_cmd = cli.add_subcommand("replay", "Fuse a recorded TUM-layout depth sequence into a map");
  replay_cmd->add_option("sequence", replay.sequence_dir, "Sequence directory (depth.txt, depth/*.png, ...)")
      ->required();
  replay_cmd->add_option("--out", replay.out_dir, "Output directory for map.yaml, map.pgm, map.png")->required();
  replay_cmd->add_option("--config", replay.config_path, "TOML config (default: built-in defaults)");
  replay_cmd->add_flag("--frame-labels", replay.frame_labels, "Also write each frame's labelled depth image");
  replay_cmd->add_option("--frames-out", replay.frames_out_dir,
                         "Write DIR/NNNNNN.png per frame: its labelled depth image beside the map so far");
  replay_cmd->add_option("--max-frames", replay.max_frames, "Stop after this many frames (0: all)");
  replay_cmd->add_flag("--quiet", replay.quiet, "No progress lines");
  replay_cmd
      ->add_option("--pose", replay.pose,
                   "Pose of each frame: sequence (its ground truth, else its accelerometer) or icp (travd's depth "
                   "odometry; writes trajectory.txt)")
      ->check(CLI::IsMember({"sequence", "icp"}));
  replay_cmd->add_option("--odometry", replay.odometry_prior_path,
                         "With --pose icp: TUM camera trajectory (e.g. wheel odometry through the mount) as the "
                         "motion prior");

  // The one depth image `label` and `bench` work on, and how to read it.
  const auto add_frame_options = [](CLI::App* cmd, travd::app::FrameOptions& frame) {
    cmd->add_option("depth", frame.depth_png, "16-bit depth PNG")->required();
    cmd->add_option("--gravity", frame.gravity, "gx,gy,gz in the camera optical frame, pointing down")->required();
    cmd->add_option("--intrinsics", frame.intrinsics, "fx,fy,cx,cy in pixels (default: Kinect)");
    cmd->add_option("--depth-scale", frame.depth_units_per_m, "PNG units per metre (default 5000)");
    cmd->add_option("--config", frame.config_path, "TOML config");
  };
  travd::app::LabelOptions label;
  auto* label_cmd = cli.add_subcommand("label", "Label a single depth image (the paper's Fig. 1)");
  add_frame_options(label_cmd, label.frame);
  label_cmd->add_option("--out", label.out_png, "Output PNG")->required();

  travd::app::BenchOptions bench;
  auto* bench_cmd = cli.add_subcommand("bench", "Time each stage and the whole frame on one depth image");
  add_frame_options(bench_cmd, bench.frame);
  bench_cmd->add_option("--repeat", bench.repeat, "Timed runs; every figure is their median (default 30)");

  travd::app::ScoreOptions score;
  auto* score_cmd = cli.add_subcommand("score", "Score a map against a ground-truth map");
  score_cmd->add_option("map", score.estimate_yaml, "Estimated map.yaml")->required();
  score_cmd->add_option("truth", score.truth_yaml, "Ground-truth map.yaml")->required();
  score_cmd->add_option("--max-wrong-pct", score.max_wrong_pct, "Fail (exit 1) above this % wrong");
  score_cmd->add_option("--max-false-traversable-pct", score.max_false_traversable_pct,
                        "Fail (exit 1) above this % false-traversable, of all evaluated cells");
  score_cmd->add_option("--max-false-traversable-of-obstacles-pct", score.max_false_traversable_of_obstacles_pct,
                        "Fail (exit 1) above this % of the truly non-traversable cells called traversable");

  travd::app::OdometryOptions odometry;
  auto* odometry_cmd = cli.add_subcommand("odometry", "Depth odometry over a TUM-layout sequence -> TUM trajectory");
  odometry_cmd->add_option("sequence", odometry.sequence_dir, "Sequence directory (depth.txt, depth/*.png, ...)")
      ->required();
  odometry_cmd->add_option("--out", odometry.out_path, "Output trajectory (TUM: timestamp tx ty tz qx qy qz qw)");
  odometry_cmd->add_option("--config", odometry.config_path, "TOML config (default: built-in defaults)");
  odometry_cmd->add_option("--intrinsics", odometry.intrinsics, "fx,fy,cx,cy in pixels (default: the sequence's)");
  odometry_cmd->add_option("--depth-scale", odometry.depth_units_per_m, "PNG units per metre (default: the sequence's)");
  odometry_cmd->add_option("--odometry", odometry.prior_path, "TUM camera trajectory to use as the motion prior");
  odometry_cmd->add_option("--max-frames", odometry.max_frames, "Stop after this many frames (0: all)");
  odometry_cmd->add_option("--score", odometry.score_path,
                           "Only score this TUM trajectory against the sequence's groundtruth.txt (ATE, RPE)");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (!*run_cmd) travd::app::unblock_daemon_signals();  // only the daemon takes them itself
  try {
    if (*run_cmd) return travd::app::run_daemon(run);
    if (*check_cmd) {
      // What `travd run` loads: a file this passes is one run starts from.
      const travd::TravdConfig config = travd::load_daemon_config(check_path);
      if (print_effective) std::fputs(travd::to_toml(config).c_str(), stdout);
      std::fprintf(stderr, "travd: %s: ok\n", check_path.c_str());
      return 0;
    }
    if (*replay_cmd) return travd::app::run_replay(replay);
    if (*label_cmd) return travd::app::run_label(label);
    if (*bench_cmd) return travd::app::run_bench(bench);
    if (*odometry_cmd) return travd::app::run_odometry(odometry);
    if (*score_cmd) return travd::app::run_score(score);
  } catch (const travd::InputError& e) {
    std::fprintf(stderr, "travd: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "travd: error: %s\n", e.what());
    return 2;
  }
  return 2;
}
