// Motion model of the depth odometry: the constant-velocity guess, optionally
// averaged over the last few tracked frames.
//
// The velocity is counted per frame, not per second: in the daemon a frame's
// timestamp is its arrival time, which on a loaded machine (and in a replay
// paced "fast") jitters by more than a frame period; scaling the guess by
// such intervals made the weak directions of degenerate views follow the
// scheduler (measured: a standing Kinect over fakenect walked 1 m under load).
// A dropped frame therefore gets half the guess; the data fix that wherever
// the view observes the motion.
//
// A window of n frames (velocity_window_frames) divides the motion from the
// oldest to the newest pose by n: the same guess for a camera moving with a
// constant body twist (exp(log(T) / n) is exactly one frame's motion), less
// noise for a standing one (a difference of poses n apart).
//
// Contract: pure, fixed capacity (kCapacity poses), no allocation. Poses are
// camera_to_map.
#pragma once

#include <array>
#include <cstddef>

#include "odometry/odometry_types.hpp"

namespace travd {

class MotionModel {
 public:
  static constexpr std::size_t kCapacity = 64;

  // window_frames in [1, kCapacity - 1]; clamped into it.
  explicit MotionModel(int window_frames);

  // Forget every pose (after a reset or a tracking loss): the next guess is rest.
  void clear() { count_ = 0; }

  // Records the pose of the newest tracked frame.
  void push(const CameraToMap& camera_to_map);

  // The predicted motion from the newest pose to the next frame, in the newest
  // pose's camera frame (p_newest = motion * p_next): the window's mean motion
  // per frame. Identity with fewer than two poses.
  [[nodiscard]] Eigen::Isometry3d predict() const;

  // The newest pose pushed: the pose the next frame's guess starts from.
  // Only meaningful after a push (clear() keeps the slot, not the meaning).
  [[nodiscard]] const CameraToMap& last() const { return newest(0); }

 private:
  [[nodiscard]] const CameraToMap& newest(std::size_t back) const {
    return poses_[(head_ + kCapacity - 1 - back) % kCapacity];
  }

  std::size_t window_frames_;
  std::array<CameraToMap, kCapacity> poses_{};
  std::size_t head_ = 0;   // next slot to write
  std::size_t count_ = 0;  // valid poses, <= kCapacity
};

}  // namespace travd
