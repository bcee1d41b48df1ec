#include "odometry/motion_model.hpp"

#include <algorithm>

#include "odometry/twist.hpp"

namespace travd {

MotionModel::MotionModel(int window_frames)
    : window_frames_(static_cast<std::size_t>(std::clamp(window_frames, 1, static_cast<int>(kCapacity) - 1))) {}

void MotionModel::push(const CameraToMap& camera_to_map) {
  poses_[head_] = camera_to_map;
  head_ = (head_ + 1) % kCapacity;
  count_ = std::min(count_ + 1, kCapacity);
}

Eigen::Isometry3d MotionModel::predict() const {
  if (count_ < 2) return Eigen::Isometry3d::Identity();
  const std::size_t frames = std::min(window_frames_, count_ - 1);
  // The window's motion (p_oldest = window_motion * p_newest) as a twist,
  // divided by its frames: for a camera moving with a constant body twist,
  // each frame's motion is the same and the window's is their product.
  const Eigen::Isometry3d window_motion = newest(frames).inverse() * newest(0);
  return odometry_detail::se3_exp(odometry_detail::se3_log(window_motion) / static_cast<double>(frames));
}

}  // namespace travd
