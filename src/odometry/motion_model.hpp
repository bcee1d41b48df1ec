// Motion model of the depth odometry: the constant-velocity guess, taken over
// a window of recent poses rather than from the last frame alone.
//
// Why a window: the frame-to-frame motion of a tracked camera carries the
// estimate's noise (~0.5 mm per frame on Kinect frames), and in a degenerate
// view the weak directions are extrapolated with this velocity for as long as
// the view stays degenerate: a standing camera then creeps off at that noise.
// The motion between the newest pose and the oldest one within window_s,
// divided by their interval, keeps the velocity of a moving camera and shrinks
// the noise of a standing one by the window's length in frames.
//
// Intervals are counted in frame periods (the window's shortest interval),
// rounded, so arrival-time jitter does not scale the guess but a dropped frame
// doubles it.
//
// Contract: pure, fixed capacity (kCapacity poses), no allocation. Poses are
// camera_to_map; timestamps in seconds, each interval counted as at least
// min_interval_s (so repeated or missing timestamps cannot divide by zero).
#pragma once

#include <array>
#include <cstddef>

#include "odometry/odometry_types.hpp"

namespace travd {

class MotionModel {
 public:
  static constexpr std::size_t kCapacity = 64;

  MotionModel(double window_s, double min_interval_s) : window_s_(window_s), min_interval_s_(min_interval_s) {}

  // Forget every pose (after a reset or a tracking loss): the next guess is rest.
  void clear() { count_ = 0; }

  // Records the pose of the newest tracked frame.
  void push(double timestamp_s, const CameraToMap& camera_to_map);

  // The predicted motion from the newest pose to a frame at timestamp_s, in
  // the newest pose's camera frame (p_newest = motion * p_current): the
  // window's mean velocity times the interval. Identity with fewer than two poses.
  [[nodiscard]] Eigen::Isometry3d predict(double timestamp_s) const;

 private:
  struct Stamped {
    double timestamp_s = 0.0;
    CameraToMap camera_to_map = CameraToMap::Identity();
  };
  [[nodiscard]] double interval_s(std::size_t back) const;  // newest(back) - newest(back + 1), >= min
  [[nodiscard]] const Stamped& newest(std::size_t back) const {
    return poses_[(head_ + kCapacity - 1 - back) % kCapacity];
  }

  double window_s_;
  double min_interval_s_;
  std::array<Stamped, kCapacity> poses_{};
  std::size_t head_ = 0;   // next slot to write
  std::size_t count_ = 0;  // valid poses, <= kCapacity
};

}  // namespace travd
