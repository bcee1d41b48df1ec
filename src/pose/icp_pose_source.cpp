#include "pose/icp_pose_source.hpp"

#include "core/geometry.hpp"

namespace travd::pose {
IcpPoseSource::IcpPoseSource(const OdometryConfig& config, const Intrinsics& intrinsics, const CameraMount& mount,
                             std::unique_ptr<UdpOdometryPoseSource> prior)
    : odometry_(config, intrinsics), mount_(mount), prior_(std::move(prior)) {}

void IcpPoseSource::start() {
  if (prior_) prior_->start();
}

void IcpPoseSource::stop() noexcept {
  if (prior_) prior_->stop();
}

std::optional<CameraToMap> IcpPoseSource::start_pose(const PoseQuery& query,
                                                     const std::optional<CameraToMap>& prior_pose) const noexcept {
  if (prior_) return prior_pose;  // "icp+udp" starts in the odometry's frame, or waits for it
  if (!query.gravity_cam) return std::nullopt;
  const std::optional<Eigen::Matrix3d> level = gravity_aligned_rotation(*query.gravity_cam);
  if (!level) return std::nullopt;
  CameraToMap start = CameraToMap::Identity();
  start.linear() = *level;
  start.translation().z() = mount_.camera_z_m;
  return start;
}

void IcpPoseSource::count(const OdometryResult& result, bool prior_used) noexcept {
  frames_.fetch_add(1, std::memory_order_relaxed);
  switch (result.status) {
    case OdometryStatus::kInitialising:
    case OdometryStatus::kGood: good_.fetch_add(1, std::memory_order_relaxed); break;
    case OdometryStatus::kDegenerate: degenerate_.fetch_add(1, std::memory_order_relaxed); break;
    case OdometryStatus::kLost: lost_.fetch_add(1, std::memory_order_relaxed); break;
  }
  if (result.new_keyframe) keyframes_.fetch_add(1, std::memory_order_relaxed);
  if (prior_used) prior_used_.fetch_add(1, std::memory_order_relaxed);
  inlier_share_.store(result.inlier_share, std::memory_order_relaxed);
  rms_residual_m_.store(result.rms_residual_m, std::memory_order_relaxed);
  weak_mask_.store(result.weak_mask, std::memory_order_relaxed);
}

PoseEstimate IcpPoseSource::lookup(const PoseQuery& query) noexcept {
  std::optional<CameraToMap> prior_pose;
  if (prior_) {
    const PoseEstimate base = prior_->lookup(query);
    if (base.status == PoseStatus::kGood) prior_pose = base.camera_to_map;
  }
  if (query.normals == nullptr) return record(pose_estimate(CameraToMap::Identity(), PoseStatus::kUnavailable, PoseReason::kIcpNoStart));
  if (!started_) {
    const std::optional<CameraToMap> start = start_pose(query, prior_pose);
    if (!start) return record(pose_estimate(CameraToMap::Identity(), PoseStatus::kUnavailable, PoseReason::kIcpNoStart));
    odometry_.reset(*start);
    started_ = true;
  }
  OdometryInput input;
  input.timestamp_s = query.capture_time_s;
  input.gravity_cam = query.gravity_cam;
  // p_previous = motion * p_current, both camera frames.
  if (prior_pose && last_prior_pose_) input.prior_motion = last_prior_pose_->inverse() * *prior_pose;
  last_prior_pose_ = prior_pose;
  // R_previous_current from the IMU: p_prev = R_prev^T R_cur p_cur. Used for
  // the guess and the weak rotations when there is no whole-motion prior.
  if (query.imu_camera_to_world && last_imu_camera_to_world_) {
    input.prior_rotation = (last_imu_camera_to_world_->conjugate() * *query.imu_camera_to_world).toRotationMatrix();
  }
  last_imu_camera_to_world_ = query.imu_camera_to_world;
  OdometryResult result;
  try {
    result = odometry_.track(*query.normals, input);
  } catch (const std::exception&) {
    // Only a frame of the wrong size gets here: a wiring error, not the data's.
    return record(pose_estimate(CameraToMap::Identity(), PoseStatus::kUnavailable, PoseReason::kIcpLost));
  }
  count(result, input.prior_motion.has_value());
  if (input.prior_rotation && !input.prior_motion) rotation_prior_used_.fetch_add(1, std::memory_order_relaxed);
  switch (result.status) {
    case OdometryStatus::kInitialising:
    case OdometryStatus::kGood: return record(pose_estimate(result.camera_to_map, PoseStatus::kGood, PoseReason::kNone));
    case OdometryStatus::kDegenerate: {
      PoseEstimate degenerate = pose_estimate(result.camera_to_map, PoseStatus::kUnreliable, PoseReason::kIcpDegenerate);
      degenerate.weak_axes = result.weak_mask;
      return record(degenerate);
    }
    case OdometryStatus::kLost: break;
  }
  return record(pose_estimate(result.camera_to_map, PoseStatus::kUnavailable, PoseReason::kIcpLost));
}

PoseSourceCounters IcpPoseSource::counters() const noexcept {
  PoseSourceCounters c = PoseSource::counters();
  if (prior_) {
    const PoseSourceCounters base = prior_->counters();
    c.has_odometry = true;
    c.by_fit = base.by_fit;
    c.history = base.history;
    c.receiver = base.receiver;
  }
  c.has_icp = true;
  c.icp.frames = frames_.load(std::memory_order_relaxed);
  c.icp.good = good_.load(std::memory_order_relaxed);
  c.icp.degenerate = degenerate_.load(std::memory_order_relaxed);
  c.icp.lost = lost_.load(std::memory_order_relaxed);
  c.icp.keyframes = keyframes_.load(std::memory_order_relaxed);
  c.icp.prior_used = prior_used_.load(std::memory_order_relaxed);
  c.icp.rotation_prior_used = rotation_prior_used_.load(std::memory_order_relaxed);
  c.icp.inlier_share = inlier_share_.load(std::memory_order_relaxed);
  c.icp.rms_residual_m = rms_residual_m_.load(std::memory_order_relaxed);
  c.icp.weak_mask = weak_mask_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace travd::pose
