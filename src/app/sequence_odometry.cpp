#include "app/sequence_odometry.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

#include "pipeline/engine.hpp"

namespace travd::app {
namespace {

CameraToMap choose_start(const TumFrame& first, const std::optional<Eigen::Isometry3d>& prior_pose) {
  if (prior_pose) return *prior_pose;
  if (first.camera_to_world) return *first.camera_to_world;
  if (first.gravity_cam) return camera_to_map_from_gravity(*first.gravity_cam).value_or(CameraToMap::Identity());
  return CameraToMap::Identity();
}

}  // namespace

SequenceOdometry::SequenceOdometry(const TumSequence& sequence, const TravdConfig& config,
                                   const Intrinsics& intrinsics, Trajectory prior)
    : sequence_(sequence),
      max_time_difference_s_(config.replay.max_time_difference_s),
      prior_(std::move(prior)),
      odometry_(config.odometry, intrinsics) {
  for (const StampedPose& p : prior_) prior_stamps_.push_back(p.timestamp_s);
  if (sequence.size() > 0) {
    start_ = choose_start(sequence.frame(0), prior_near(sequence.frame(0).timestamp_s));
  }
  odometry_.reset(start_);
}

std::optional<Eigen::Isometry3d> SequenceOdometry::prior_near(double timestamp_s) const {
  if (prior_stamps_.empty()) return std::nullopt;
  const std::size_t i = nearest_index(prior_stamps_, timestamp_s);
  if (std::abs(prior_stamps_[i] - timestamp_s) > max_time_difference_s_) return std::nullopt;
  return prior_[i].pose;
}

OdometryResult SequenceOdometry::track(std::size_t index, const NormalImage& image) {
  const TumFrame& frame = sequence_.frame(index);
  OdometryInput input;
  input.timestamp_s = frame.timestamp_s;
  input.gravity_cam = frame.gravity_cam;
  const auto prior_pose = prior_near(frame.timestamp_s);
  if (prior_pose && previous_prior_) input.prior_motion = previous_prior_->inverse() * *prior_pose;
  previous_prior_ = prior_pose;

  const OdometryResult r = odometry_.track(image, input);
  ++frames_;
  keyframes_ += r.new_keyframe ? 1 : 0;
  lost_ += r.status == OdometryStatus::kLost ? 1 : 0;
  if (r.status == OdometryStatus::kDegenerate || r.status == OdometryStatus::kLost) {
    ++flagged_[std::string(to_string(r.status)) + " (" + to_string(r.reason) + ")"];
  }
  return r;
}

void print_flagged(const std::map<std::string, std::size_t>& flagged) {
  if (flagged.empty()) std::printf("flagged: none\n");
  for (const auto& [what, count] : flagged) std::printf("flagged: %zu frames %s\n", count, what.c_str());
}

}  // namespace travd::app
