#include "odometry/motion_model.hpp"

#include <algorithm>
#include <cmath>

#include "odometry/twist.hpp"

namespace travd {

void MotionModel::push(double timestamp_s, const CameraToMap& camera_to_map) {
  poses_[head_] = Stamped{timestamp_s, camera_to_map};
  head_ = (head_ + 1) % kCapacity;
  count_ = std::min(count_ + 1, kCapacity);
}

double MotionModel::interval_s(std::size_t back) const {
  return std::max(newest(back).timestamp_s - newest(back + 1).timestamp_s, min_interval_s_);
}

Eigen::Isometry3d MotionModel::predict(double timestamp_s) const {
  if (count_ < 2) return Eigen::Isometry3d::Identity();
  // The oldest pose still within the window (at least the one before last),
  // and the frame period: the shortest interval among them.
  double span_s = 0.0;
  double period_s = interval_s(0);
  std::size_t back = 0;
  while (back + 1 < count_) {
    const double step_s = interval_s(back);
    if (back > 0 && span_s + step_s > window_s_) break;
    span_s += step_s;
    period_s = std::min(period_s, step_s);
    ++back;
  }
  // Intervals are counted in frame periods, rounded: timestamps taken on
  // arrival jitter by 10 % (TUM's do), and that jitter must not scale the
  // guess, but a dropped frame must double it.
  const auto periods = [period_s](double seconds) { return std::max(1.0, std::round(seconds / period_s)); };
  double window_periods = 0.0;
  for (std::size_t k = 0; k < back; ++k) window_periods += periods(interval_s(k));
  const double ahead_periods = periods(std::max(timestamp_s - newest(0).timestamp_s, min_interval_s_));
  // The window's motion (p_oldest = window_motion * p_newest) as a twist,
  // scaled to the coming interval: for a camera moving with a constant body
  // twist, each period's motion is the same and the window's is their product.
  const Eigen::Isometry3d window_motion = newest(back).camera_to_map.inverse() * newest(0).camera_to_map;
  return odometry_detail::se3_exp(odometry_detail::se3_log(window_motion) * (ahead_periods / window_periods));
}

}  // namespace travd
