// travd-sim: writes a simulated Kinect v1 sequence of a built-in scene, with
// its ground-truth traversability map, in the TUM RGB-D layout.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <vector>

#include "core/error.hpp"
#include "sim/simulation.hpp"

int main(int argc, char** argv) {
  CLI::App app{"travd-sim: simulated Kinect v1 depth sequences with ground truth for travd"};
  std::string scene_name = "lab";
  std::string out_dir;
  travd::sim::SimulationConfig config;
  double rate_hz = 0.0, speed_mps = 0.0, camera_height_m = 0.0, pitch_deg = 0.0, turn_deg_s = 0.0;
  bool no_noise = false;
  bool no_ground_truth = false;

  app.add_option("--scene", scene_name, "Scene: lab, niche, catacomb or random (seeded, see --scene-seed)")
      ->check(CLI::IsMember(travd::sim::scene_names()))
      ->capture_default_str();
  app.add_option("--out", out_dir, "Output directory (created when missing; files in it are overwritten)")
      ->required();
  app.add_option("--width", config.width_px, "Depth image width, px")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_option("--height", config.height_px, "Depth image height, px")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_option("--frames", config.frames, "Number of frames (default: the scene's whole pass)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--seed", config.seed, "Noise seed")->capture_default_str();
  std::uint64_t scene_seed = 0;
  auto* scene_seed_option =
      app.add_option("--scene-seed", scene_seed, "Layout seed of --scene random (default: --seed)");
  auto* rate = app.add_option("--rate-hz", rate_hz, "Frame rate, Hz (default 30)")->check(CLI::Range(0.1, 1000.0));
  auto* speed =
      app.add_option("--speed-mps", speed_mps, "Driving speed, m/s (default 0.3)")->check(CLI::Range(0.0, 5.0));
  auto* height =
      app.add_option("--camera-height-m", camera_height_m, "Camera height above the robot's floor, m (default 0.55)")
          ->check(CLI::Range(0.05, 3.0));
  auto* pitch = app.add_option("--pitch-deg", pitch_deg, "Camera pitch below the horizon, deg (default 20)")
                    ->check(CLI::Range(-45.0, 80.0));
  auto* turn = app.add_option("--turn-deg-s", turn_deg_s, "Turn rate, deg/s, > 0 turns left (default 0)")
                   ->check(CLI::Range(-45.0, 45.0));
  std::vector<double> intrinsics;
  app.add_option("--intrinsics", intrinsics,
                 "fx,fy,cx,cy of the rendered image, px (default: the Kinect v1 colour camera's 525, 525, 319.5, "
                 "239.5 scaled to --width/--height, as TUM's registered depth)")
      ->delimiter(',')
      ->expected(4);
  app.add_flag("--no-noise", no_noise, "Ideal depth: no noise, quantisation or dropouts");
  app.add_flag("--no-ground-truth", no_ground_truth, "Skip the ground-truth map");
  travd::sim::WheelOdometryConfig& odometry = config.wheel_odometry;
  bool no_odometry = false;
  app.add_flag("--no-odometry", no_odometry, "Do not write odometry.txt (the wheel-odometry-like trajectory)");
  app.add_option("--odometry-drift-deg-per-m", odometry.heading_drift_deg_per_m,
                 "odometry.txt: systematic heading drift, deg per metre driven")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  app.add_option("--odometry-scale-error", odometry.scale_error, "odometry.txt: distance scale error (0.02: 2 % long)")
      ->check(CLI::Range(-0.5, 0.5))
      ->capture_default_str();
  app.add_option("--odometry-noise", odometry.distance_noise_fraction,
                 "odometry.txt: sigma of each step's length, relative")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--odometry-heading-noise-deg", odometry.heading_noise_deg_per_sqrt_m,
                 "odometry.txt: heading random walk, deg per sqrt(metre)")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    travd::sim::SceneSetup setup = travd::sim::make_scene(scene_name, *scene_seed_option ? scene_seed : config.seed);
    if (*rate) setup.trajectory.rate_hz = rate_hz;
    if (*speed) setup.trajectory.speed_mps = speed_mps;
    if (*height) setup.trajectory.camera_height_m = camera_height_m;
    if (*pitch) setup.trajectory.camera_pitch_down_deg = pitch_deg;
    if (*turn) setup.trajectory.turn_rate_deg_s = turn_deg_s;
    if (no_noise) {
      config.kinect.add_noise = false;
      config.kinect.quantise = false;
      config.kinect.dropouts = false;
    }
    config.write_ground_truth = !no_ground_truth;
    if (!intrinsics.empty()) {
      travd::Intrinsics k;
      k.width_px = config.width_px;
      k.height_px = config.height_px;
      k.fx_px = intrinsics[0];
      k.fy_px = intrinsics[1];
      k.cx_px = intrinsics[2];
      k.cy_px = intrinsics[3];
      config.intrinsics = k;
    }
    odometry.enabled = !no_odometry;

    const travd::sim::SimulationReport r = travd::sim::run_simulation(setup, config, out_dir);
    std::printf("%s: %d frames %dx%d into %s\n", scene_name.c_str(), r.frames, config.width_px, config.height_px,
                out_dir.c_str());
    std::printf("  valid pixels %.1f%%, render %.2f s, write %.2f s\n", 100.0 * r.valid_pixel_fraction, r.render_s,
                r.write_s);
    if (config.write_ground_truth) {
      std::printf("  ground truth: %zu covered columns, %zu surface samples, %zu traversable + %zu non-traversable "
                  "cells, %.2f s\n",
                  r.covered_columns, r.surface_samples, r.truth_traversable, r.truth_non_traversable,
                  r.ground_truth_s);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "travd-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
