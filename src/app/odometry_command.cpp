// travd odometry: the depth odometry over a recorded TUM-layout sequence.
//
// Runs normals + DepthOdometry frame by frame, writes the camera trajectory in
// the TUM format and prints a summary: frames, median ms per frame (odometry
// and normals apart), the frames flagged and why, and ATE / RPE when the
// sequence has groundtruth.txt. --score TRAJ.txt scores a trajectory from
// elsewhere against the same ground truth with the same scorer, without
// running anything else (the Open3D anchor of bench/odometry_fr1_xyz.sh).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "acquire/tum_sequence.hpp"
#include "app/commands.hpp"
#include "app/sequence_odometry.hpp"
#include "app/timing.hpp"
#include "config/config.hpp"
#include "core/error.hpp"
#include "eval/tum_trajectory.hpp"
#include "normals/normals.hpp"
#include "odometry/depth_odometry.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {
namespace {

// Prints ATE / RPE of estimate against the sequence's groundtruth.txt; false without one.
bool print_score(const std::string& sequence_dir, const Trajectory& estimate, const char* label) {
  const std::string truth_path = (std::filesystem::path(sequence_dir) / "groundtruth.txt").string();
  if (!std::filesystem::exists(truth_path)) return false;
  const TrajectoryScore s = score_trajectory(read_tum_trajectory(truth_path), estimate);
  std::printf("%s: ATE %.4f m (max %.4f, %zu poses, %zu unmatched), RPE over 1 s %.4f m/s %.3f deg/s (%zu pairs)\n",
              label, s.ate_rmse_m, s.ate_max_m, s.associated, s.unmatched, s.rpe_translation_m_per_s,
              s.rpe_rotation_deg_per_s, s.rpe_pairs);
  return true;
}

Intrinsics intrinsics_for(const TumSequence& sequence, const std::string& text) {
  Intrinsics k = sequence.intrinsics();
  if (text.empty()) return k;
  const std::vector<double> v = parse_number_list(text, 4, "--intrinsics");
  if (v[0] <= 0 || v[1] <= 0) throw InputError("--intrinsics", "focal lengths must be positive");
  k.fx_px = v[0];
  k.fy_px = v[1];
  k.cx_px = v[2];
  k.cy_px = v[3];
  return k;
}

}  // namespace

int run_odometry(const OdometryOptions& options) {
  if (!options.score_path.empty()) {
    if (!print_score(options.sequence_dir, read_tum_trajectory(options.score_path), "score")) {
      throw InputError(options.sequence_dir, "no groundtruth.txt to score against");
    }
    return 0;
  }
  if (options.out_path.empty()) throw InputError("--out", "required (or --score TRAJ.txt)");
  const TravdConfig config = options.config_path.empty() ? TravdConfig{} : load_config(options.config_path);
  const double max_dt = config.replay.max_time_difference_s;
  const TumSequence sequence = TumSequence::open(options.sequence_dir, max_dt);
  const Intrinsics intrinsics = intrinsics_for(sequence, options.intrinsics);
  const double units_per_m = options.depth_units_per_m.value_or(sequence.depth_units_per_m());
  if (!(units_per_m > 0.0)) throw InputError("--depth-scale", "must be positive");

  const std::size_t total =
      options.max_frames > 0 ? std::min(options.max_frames, sequence.size()) : sequence.size();
  if (total == 0) throw InputError(options.sequence_dir + "/depth.txt", "no frames");

  NormalEstimator normals(config.normals, intrinsics);
  SequenceOdometry odometry(sequence, config, intrinsics,
                            options.prior_path.empty() ? Trajectory{} : read_tum_trajectory(options.prior_path));
  DepthImage depth;
  Gray16Image raw;
  std::string depth_path;
  NormalImage image;
  Trajectory estimate;
  std::vector<double> odometry_ms, normals_ms;
  std::size_t bad_frames = 0;
  for (std::size_t i = 0; i < total; ++i) {
    const TumFrame& frame = sequence.frame(i);
    try {
      sequence.depth_path(i, depth_path);
      read_png_gray16(depth_path, raw);
      if (raw.width_px != intrinsics.width_px || raw.height_px != intrinsics.height_px) {
        throw InputError(depth_path, "image size differs from the sequence's first image");
      }
      depth_from_gray16(raw, units_per_m, depth);
    } catch (const InputError& e) {
      ++bad_frames;  // a bad frame costs that frame; odometry bridges it with its prediction
      std::fprintf(stderr, "travd: frame %zu skipped: %s\n", i, e.what());
      continue;
    }
    const Clock::time_point normals_start = Clock::now();
    normals.compute(depth, image);
    normals_ms.push_back(ms_since(normals_start));

    const Clock::time_point odometry_start = Clock::now();
    const OdometryResult r = odometry.track(i, image);
    odometry_ms.push_back(ms_since(odometry_start));
    estimate.push_back({frame.timestamp_s, r.camera_to_map});
  }
  write_tum_trajectory(options.out_path, estimate,
                       "travd odometry " + options.sequence_dir + "\ntimestamp tx ty tz qx qy qz qw");

  std::printf("odometry: %zu frames (%zu bad), %zu keyframes; median %.2f ms per frame (+ normals %.2f ms); wrote %s\n",
              estimate.size(), bad_frames, odometry.keyframes(), median(odometry_ms), median(normals_ms),
              options.out_path.c_str());
  print_flagged(odometry.flagged());
  print_score(options.sequence_dir, estimate, "odometry");
  return bad_frames > 0 ? 3 : 0;
}

}  // namespace travd::app
