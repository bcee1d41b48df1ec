// One simulator run: drive through a scene, render every frame with the
// Kinect model, write the TUM sequence, then compute and write the ground
// truth of what was seen.
//
// Contract: everything written goes to out_dir (see tum_writer.hpp, plus
// groundtruth_map.{yaml,pgm,png} through io/map_files.hpp). The result is a
// function of the scene, the configuration and the seed only. File problems
// throw InputError naming the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "sim/ground_truth.hpp"
#include "sim/kinect_model.hpp"
#include "sim/scenes.hpp"
#include "sim/wheel_odometry.hpp"

namespace travd::sim {

struct SimulationConfig {
  int width_px = 640;
  int height_px = 480;
  int frames = 0;  // 0 = the scene's default
  std::uint64_t seed = 1;
  double accelerometer_noise_mps2 = 0.02;  // per axis, Gaussian sigma
  double depth_units_per_m = 5000.0;
  KinectConfig kinect;
  GroundTruthConfig ground_truth;
  WheelOdometryConfig wheel_odometry;  // odometry.txt (enabled by default)
  bool write_ground_truth = true;
  // The rendered camera; default Intrinsics::kinect_default at width x height.
  std::optional<Intrinsics> intrinsics;
};

struct SimulationReport {
  int frames = 0;
  double valid_pixel_fraction = 0.0;
  double render_s = 0.0;  // ray casting and sensor model
  double write_s = 0.0;   // PNG and text files
  double ground_truth_s = 0.0;
  std::size_t covered_columns = 0;
  std::size_t surface_samples = 0;
  std::size_t truth_traversable = 0;      // evaluated cells of the written map
  std::size_t truth_non_traversable = 0;
};

SimulationReport run_simulation(const SceneSetup& setup, const SimulationConfig& config,
                                const std::filesystem::path& out_dir);

}  // namespace travd::sim
