#include "sim/simulation.hpp"

#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "sim/renderer.hpp"
#include "sim/tum_writer.hpp"

namespace travd::sim {
namespace {

constexpr std::uint64_t kDepthNoiseStream = 1;
constexpr std::uint64_t kAccelerometerStream = 2;
constexpr std::uint64_t kWheelOdometryStream = 3;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Enough columns to hold every point any frame can see: the drive's bounding
// box grown by the longest ray that can still give a valid depth.
CoverageMask coverage_for_drive(const TrajectoryConfig& trajectory, int frames, double reach_m, double cell_m) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (int f = 0; f < frames; ++f) {
    const Eigen::Vector3d p = trajectory_at(trajectory, frame_elapsed_s(trajectory, f)).camera_to_world.translation();
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  lo.array() -= reach_m;
  hi.array() += reach_m;
  const auto min_ix = static_cast<std::int32_t>(std::floor(lo.x() / cell_m));
  const auto min_iy = static_cast<std::int32_t>(std::floor(lo.y() / cell_m));
  const auto max_ix = static_cast<std::int32_t>(std::floor(hi.x() / cell_m));
  const auto max_iy = static_cast<std::int32_t>(std::floor(hi.y() / cell_m));
  return CoverageMask(cell_m, min_ix, min_iy, max_ix - min_ix + 1, max_iy - min_iy + 1);
}

}  // namespace

SimulationReport run_simulation(const SceneSetup& setup, const SimulationConfig& config,
                                const std::filesystem::path& out_dir) {
  const int frames = config.frames > 0 ? config.frames : setup.default_frames;
  if (config.width_px <= 0 || config.height_px <= 0) throw InputError("--width/--height", "must be positive");
  if (!(setup.trajectory.rate_hz > 0.0)) throw InputError("--rate-hz", "must be positive");
  const Intrinsics intrinsics =
      config.intrinsics ? *config.intrinsics : Intrinsics::kinect_default(config.width_px, config.height_px);
  if (intrinsics.width_px != config.width_px || intrinsics.height_px != config.height_px ||
      !(intrinsics.fx_px > 0.0) || !(intrinsics.fy_px > 0.0)) {
    throw InputError("--intrinsics", "must have positive focal lengths at --width x --height");
  }

  DepthRenderer renderer(setup.scene, intrinsics, config.kinect);
  const double cell_m = config.ground_truth.grid.cell_m;
  CoverageMask coverage = coverage_for_drive(setup.trajectory, frames, renderer.max_ray_m() + cell_m, cell_m);

  TumWriter writer(out_dir, intrinsics, config.depth_units_per_m,
                   setup.description + "; seed " + std::to_string(config.seed));
  DepthImage depth;
  depth.resize(intrinsics.width_px, intrinsics.height_px);
  SimulationReport report;
  report.frames = frames;
  std::size_t valid_pixels = 0;
  SimRandom accelerometer_noise = SimRandom::for_stream(config.seed, kAccelerometerStream, 0);
  WheelOdometry wheel_odometry(config.wheel_odometry, SimRandom::for_stream(config.seed, kWheelOdometryStream, 0));
  const WheelOdometryConfig& wo = config.wheel_odometry;
  char odometry_description[160];
  std::snprintf(odometry_description, sizeof odometry_description,
                "heading drift %.3g deg/m, scale error %.3g, distance noise %.3g, heading noise %.3g deg/sqrt(m); seed %llu",
                wo.heading_drift_deg_per_m, wo.scale_error, wo.distance_noise_fraction, wo.heading_noise_deg_per_sqrt_m,
                static_cast<unsigned long long>(config.seed));

  for (int f = 0; f < frames; ++f) {
    const TrajectorySample sample = trajectory_at(setup.trajectory, frame_elapsed_s(setup.trajectory, f));
    const Clock::time_point render_start = Clock::now();
    SimRandom depth_noise = SimRandom::for_stream(config.seed, kDepthNoiseStream, static_cast<std::uint64_t>(f));
    renderer.render(sample.camera_to_world, depth_noise, depth, &coverage);
    report.render_s += seconds_since(render_start);
    for (const float z : depth.depth_m) valid_pixels += z > 0.0f ? 1u : 0u;

    Eigen::Vector3d accel = sample.specific_force_cam_mps2;
    for (int axis = 0; axis < 3; ++axis) {
      accel[axis] += config.accelerometer_noise_mps2 * accelerometer_noise.gaussian();
    }
    const Clock::time_point write_start = Clock::now();
    writer.write_frame(f, sample.timestamp_s, depth, sample.camera_to_world, accel);
    if (wo.enabled) {
      writer.write_odometry(sample.timestamp_s, wheel_odometry.update(sample.camera_to_world), odometry_description);
    }
    report.write_s += seconds_since(write_start);
  }
  const Clock::time_point finish_start = Clock::now();
  writer.finish();
  report.write_s += seconds_since(finish_start);
  report.valid_pixel_fraction =
      static_cast<double>(valid_pixels) / (static_cast<double>(depth.pixel_count()) * std::max(frames, 1));
  report.covered_columns = coverage.covered_count();

  if (config.write_ground_truth) {
    const Clock::time_point truth_start = Clock::now();
    // Margin: the step radius plus the slope filter's arm, and a cell to spare.
    const LabelConfig& label = config.ground_truth.label;
    const double margin_m = label.step_radius_m + (label.slope_filter_arm_cells + 2) * cell_m;
    const SampleRegion region = region_for_coverage(coverage, margin_m);
    const GroundTruth truth = compute_ground_truth(setup.scene, region, config.ground_truth);
    report.surface_samples = truth.surface_samples;
    const MapRaster raster = ground_truth_raster(truth, coverage);
    for (const std::uint8_t v : raster.cells) {
      report.truth_traversable += v == kMapTraversable ? 1u : 0u;
      report.truth_non_traversable += v == kMapNonTraversable ? 1u : 0u;
    }
    write_map(raster, out_dir.string(), "groundtruth_map");
    report.ground_truth_s = seconds_since(truth_start);
  }
  return report;
}

}  // namespace travd::sim
