// Trajectory accuracy as the TUM RGB-D benchmark defines it (Sturm et al.,
// IROS 2012): absolute trajectory error (ATE) and relative pose error (RPE).
//
//   association  each estimated pose is paired with the ground-truth pose of
//                nearest timestamp, if within max_time_difference_s; unpaired
//                estimates are left out (and counted).
//   ATE          RMSE of the position differences after the one rigid motion
//                (Horn / Umeyama, no scale) that best aligns the estimated
//                positions with the true ones over the whole trajectory.
//   RPE          for every associated pose i, the pose j whose timestamp is
//                nearest t_i + delta_s (pairs whose j misses t_i + delta_s by
//                more than max_time_difference_s are skipped, e.g. at the end):
//                E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) with Q truth and P estimate;
//                RMSE of |translation(E)| and of angle(E), divided by delta_s
//                (so m/s and deg/s for delta = 1 s). Needs no alignment.
//
// Contract: pure functions of their arguments; timestamps of each trajectory
// strictly increasing (std::invalid_argument otherwise). Too few pairs (< 3
// for ATE, none for RPE) give NaN for that figure, never an exception.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

namespace travd {

struct StampedPose {
  double timestamp_s = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // camera to world
};
using Trajectory = std::vector<StampedPose>;

struct TrajectoryScoreConfig {
  double max_time_difference_s = 0.02;  // the benchmark's association default
  double rpe_delta_s = 1.0;
};

struct TrajectoryScore {
  std::size_t associated = 0;  // estimated poses paired with ground truth
  std::size_t unmatched = 0;   // estimated poses without ground truth in reach
  double ate_rmse_m = 0.0;
  double ate_max_m = 0.0;
  std::size_t rpe_pairs = 0;
  double rpe_translation_m_per_s = 0.0;  // RMSE / delta
  double rpe_rotation_deg_per_s = 0.0;   // RMSE / delta
  Eigen::Isometry3d alignment = Eigen::Isometry3d::Identity();  // estimate -> truth frame (ATE)
};

// Index of the element of stamps (strictly increasing) nearest t; stamps non-empty.
[[nodiscard]] std::size_t nearest_index(const std::vector<double>& stamps, double t);

[[nodiscard]] TrajectoryScore score_trajectory(const Trajectory& truth, const Trajectory& estimate,
                                               const TrajectoryScoreConfig& config = {});

}  // namespace travd
