#include "eval/trajectory_score.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Geometry>

#include "core/angles.hpp"

namespace travd {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> stamps_of(const Trajectory& trajectory, const char* what) {
  std::vector<double> stamps;
  stamps.reserve(trajectory.size());
  for (const StampedPose& p : trajectory) {
    if (!stamps.empty() && !(p.timestamp_s > stamps.back())) {
      throw std::invalid_argument(std::string("score_trajectory: ") + what + " timestamps must increase strictly");
    }
    stamps.push_back(p.timestamp_s);
  }
  return stamps;
}

// Through the quaternion: acos of the trace loses half the digits near 0.
double rotation_angle_deg(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return degrees_from_radians(2.0 * std::atan2(q.vec().norm(), std::abs(q.w())));
}

}  // namespace

std::size_t nearest_index(const std::vector<double>& stamps, double t) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
  auto i = static_cast<std::size_t>(it - stamps.begin());
  if (i == stamps.size() || (i > 0 && t - stamps[i - 1] <= stamps[i] - t)) --i;
  return i;
}

TrajectoryScore score_trajectory(const Trajectory& truth, const Trajectory& estimate,
                                 const TrajectoryScoreConfig& config) {
  const std::vector<double> truth_stamps = stamps_of(truth, "ground-truth");
  const std::vector<double> estimate_stamps = stamps_of(estimate, "estimated");
  TrajectoryScore score;
  // Associated pairs, in estimate order: (estimate index, truth index).
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < estimate.size() && !truth.empty(); ++i) {
    const std::size_t j = nearest_index(truth_stamps, estimate_stamps[i]);
    if (std::abs(truth_stamps[j] - estimate_stamps[i]) <= config.max_time_difference_s) pairs.emplace_back(i, j);
  }
  score.associated = pairs.size();
  score.unmatched = estimate.size() - pairs.size();

  if (pairs.size() >= 3) {
    Eigen::Matrix3Xd from(3, static_cast<Eigen::Index>(pairs.size()));
    Eigen::Matrix3Xd to(3, static_cast<Eigen::Index>(pairs.size()));
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      from.col(static_cast<Eigen::Index>(k)) = estimate[pairs[k].first].pose.translation();
      to.col(static_cast<Eigen::Index>(k)) = truth[pairs[k].second].pose.translation();
    }
    score.alignment = Eigen::Isometry3d(Eigen::Matrix4d(Eigen::umeyama(from, to, false)));
    double sum_sq = 0.0;
    for (Eigen::Index k = 0; k < from.cols(); ++k) {
      const double e = (score.alignment * Eigen::Vector3d(from.col(k)) - to.col(k)).norm();
      sum_sq += e * e;
      score.ate_max_m = std::max(score.ate_max_m, e);
    }
    score.ate_rmse_m = std::sqrt(sum_sq / static_cast<double>(from.cols()));
  } else {
    score.ate_rmse_m = score.ate_max_m = kNaN;
  }

  // RPE over the associated poses, pairs (i, j) about delta apart in estimate time.
  std::vector<double> associated_stamps;
  associated_stamps.reserve(pairs.size());
  for (const auto& [e, t] : pairs) associated_stamps.push_back(estimate_stamps[e]);
  double trans_sq = 0.0, rot_sq = 0.0;
  for (std::size_t a = 0; a < pairs.size(); ++a) {
    const double target = associated_stamps[a] + config.rpe_delta_s;
    const std::size_t b = nearest_index(associated_stamps, target);
    if (b == a || std::abs(associated_stamps[b] - target) > config.max_time_difference_s) continue;
    const Eigen::Isometry3d truth_rel = truth[pairs[a].second].pose.inverse() * truth[pairs[b].second].pose;
    const Eigen::Isometry3d est_rel = estimate[pairs[a].first].pose.inverse() * estimate[pairs[b].first].pose;
    const Eigen::Isometry3d error = truth_rel.inverse() * est_rel;
    trans_sq += error.translation().squaredNorm();
    const double angle = rotation_angle_deg(error.linear());
    rot_sq += angle * angle;
    ++score.rpe_pairs;
  }
  if (score.rpe_pairs > 0) {
    const auto n = static_cast<double>(score.rpe_pairs);
    score.rpe_translation_m_per_s = std::sqrt(trans_sq / n) / config.rpe_delta_s;
    score.rpe_rotation_deg_per_s = std::sqrt(rot_sq / n) / config.rpe_delta_s;
  } else {
    score.rpe_translation_m_per_s = score.rpe_rotation_deg_per_s = kNaN;
  }
  return score;
}

}  // namespace travd
