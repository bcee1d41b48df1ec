// travd's depth odometry over a recorded sequence: the part `travd odometry`
// and `travd replay --pose icp` share, so both start, take priors and count
// verdicts the same way (issue 8).
//
// Start pose: the prior trajectory's pose at the first frame when a prior is
// given, else the first frame's ground-truth pose, else the camera at the
// origin of its gravity-aligned frame (identity without an accelerometer), so
// trajectories and maps can be scored against ground truth in its own frame.
// Priors per frame: the frame's accelerometer (gravity) and, with a prior
// trajectory, its motion between this frame and the previous tracked one
// (poses within replay.max_time_difference_s of the frames).
//
// Contract: no I/O beyond what the caller passes in; track() must be called
// with the frames in order (a skipped frame is simply not passed).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "config/config.hpp"
#include "eval/trajectory_score.hpp"
#include "odometry/depth_odometry.hpp"

namespace travd::app {

class SequenceOdometry {
 public:
  // prior: a TUM camera trajectory in the map frame (empty: none).
  SequenceOdometry(const TumSequence& sequence, const TravdConfig& config, const Intrinsics& intrinsics,
                   Trajectory prior);

  [[nodiscard]] const CameraToMap& start_pose() const { return start_; }

  // Tracks frame `index` of the sequence, given its points and normals.
  OdometryResult track(std::size_t index, const NormalImage& image);

  // Frames tracked, keyframes taken, and "status (reason)" -> count for the
  // degenerate and lost ones.
  [[nodiscard]] std::size_t frames() const { return frames_; }
  [[nodiscard]] std::size_t keyframes() const { return keyframes_; }
  [[nodiscard]] std::size_t lost() const { return lost_; }
  [[nodiscard]] const std::map<std::string, std::size_t>& flagged() const { return flagged_; }

 private:
  [[nodiscard]] std::optional<Eigen::Isometry3d> prior_near(double timestamp_s) const;

  const TumSequence& sequence_;
  double max_time_difference_s_;
  Trajectory prior_;
  std::vector<double> prior_stamps_;
  CameraToMap start_ = CameraToMap::Identity();
  DepthOdometry odometry_;
  std::optional<Eigen::Isometry3d> previous_prior_;
  std::size_t frames_ = 0, keyframes_ = 0, lost_ = 0;
  std::map<std::string, std::size_t> flagged_;
};

// One line per flagged kind ("flagged: 12 frames degenerate (weak_directions)"),
// or "flagged: none", on stdout.
void print_flagged(const std::map<std::string, std::size_t>& flagged);

}  // namespace travd::app
