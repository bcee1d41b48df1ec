#include "pose/pose_source.hpp"

#include <stdexcept>

#include "core/geometry.hpp"
#include "pose/icp_pose_source.hpp"

namespace travd::pose {
namespace {

static_assert(static_cast<std::size_t>(PoseReason::kOdometryImplausible) + 1 == kPoseReasonCount);
static_assert(static_cast<std::size_t>(PoseFit::kContended) + 1 == kPoseFitCount);

PoseEstimate unavailable(PoseReason reason) noexcept {
  return pose_estimate(CameraToMap::Identity(), PoseStatus::kUnavailable, reason);
}

PoseReason reason_for(PoseFit fit) noexcept {
  switch (fit) {
    case PoseFit::kInterpolated:
    case PoseFit::kExtrapolated: return PoseReason::kNone;
    case PoseFit::kEmpty: return PoseReason::kOdometryEmpty;
    case PoseFit::kTooOld: return PoseReason::kOdometryTooOld;
    case PoseFit::kTooNew: return PoseReason::kOdometryTooNew;
    case PoseFit::kGapTooLarge: return PoseReason::kOdometryGap;
    case PoseFit::kContended: return PoseReason::kOdometryContended;
  }
  return PoseReason::kOdometryEmpty;
}

}  // namespace

const char* to_string(PoseStatus status) noexcept {
  switch (status) {
    case PoseStatus::kGood: return "good";
    case PoseStatus::kUnreliable: return "unreliable";
    case PoseStatus::kUnavailable: return "unavailable";
  }
  return "unknown";
}

const char* to_string(PoseReason reason) noexcept {
  switch (reason) {
    case PoseReason::kNone: return "none";
    case PoseReason::kNoGroundTruth: return "no_ground_truth";
    case PoseReason::kNoGravity: return "no_gravity";
    case PoseReason::kOdometryEmpty: return "odometry_empty";
    case PoseReason::kOdometryTooOld: return "odometry_too_old";
    case PoseReason::kOdometryTooNew: return "odometry_too_new";
    case PoseReason::kOdometryGap: return "odometry_gap";
    case PoseReason::kOdometryContended: return "odometry_contended";
    case PoseReason::kIcpDegenerate: return "icp_degenerate";
    case PoseReason::kIcpLost: return "icp_lost";
    case PoseReason::kIcpNoStart: return "icp_no_start";
    case PoseReason::kOdometryImplausible: return "odometry_implausible";
  }
  return "unknown";
}

PoseEstimate PoseSource::record(const PoseEstimate& e) noexcept {
  lookups_.fetch_add(1, std::memory_order_relaxed);
  switch (e.status) {
    case PoseStatus::kGood: good_.fetch_add(1, std::memory_order_relaxed); break;
    case PoseStatus::kUnreliable: unreliable_.fetch_add(1, std::memory_order_relaxed); break;
    case PoseStatus::kUnavailable: unavailable_.fetch_add(1, std::memory_order_relaxed); break;
  }
  by_reason_[static_cast<std::size_t>(e.reason)].fetch_add(1, std::memory_order_relaxed);
  return e;
}

PoseSourceCounters PoseSource::counters() const noexcept {
  PoseSourceCounters c;
  c.lookups = lookups_.load(std::memory_order_relaxed);
  c.good = good_.load(std::memory_order_relaxed);
  c.unreliable = unreliable_.load(std::memory_order_relaxed);
  c.unavailable = unavailable_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < kPoseReasonCount; ++i) c.by_reason[i] = by_reason_[i].load(std::memory_order_relaxed);
  return c;
}

PoseSource::Level PoseSource::level_for(const std::optional<Eigen::Vector3d>& gravity_cam) noexcept {
  Level level;
  if (gravity_cam) {
    if (const auto rotation = gravity_aligned_rotation(*gravity_cam)) {
      level_from_camera_ = *rotation;
      have_level_ = true;
      level.fresh = true;
    }
  }
  if (have_level_) level.level_from_camera = &level_from_camera_;
  return level;
}

PoseEstimate ReplayPoseSource::lookup(const PoseQuery& query) noexcept {
  if (query.ground_truth_camera_to_map) {
    last_ = *query.ground_truth_camera_to_map;
    have_last_ = true;
    (void)level_for(query.gravity_cam);  // keeps the tilt current for frames without ground truth
    return record(pose_estimate(last_, PoseStatus::kGood, PoseReason::kNone));
  }
  const Level level = level_for(query.gravity_cam);
  if (have_last_) {
    if (!level.fresh) return record(pose_estimate(last_, PoseStatus::kUnreliable, PoseReason::kNoGroundTruth));
    // Hold where the camera was and where it looked, but take the tilt the
    // frame measured: a held tilt would tip the whole frame's labels.
    const CameraToMap held = compose_camera_to_map(*level.level_from_camera, last_.translation(),
                                                   camera_heading_rad(last_.linear()), CameraMount{});
    return record(pose_estimate(held, PoseStatus::kUnreliable, PoseReason::kNoGroundTruth));
  }
  if (level.level_from_camera != nullptr) {
    return record(pose_estimate(compose_camera_to_map(*level.level_from_camera, Eigen::Vector3d::Zero(), 0.0, CameraMount{}),
                           PoseStatus::kUnreliable, PoseReason::kNoGroundTruth));
  }
  return record(unavailable(PoseReason::kNoGroundTruth));
}

PoseEstimate NoPoseSource::lookup(const PoseQuery& query) noexcept {
  const Level level = level_for(query.gravity_cam);
  if (level.level_from_camera == nullptr) return record(unavailable(PoseReason::kNoGravity));
  CameraToMap camera_to_map = CameraToMap::Identity();
  camera_to_map.linear() = *level.level_from_camera;
  return record(level.fresh ? pose_estimate(camera_to_map, PoseStatus::kGood, PoseReason::kNone)
                            : pose_estimate(camera_to_map, PoseStatus::kUnreliable, PoseReason::kNoGravity));
}

UdpOdometryPoseSource::UdpOdometryPoseSource(const UdpOdometryPoseSourceConfig& config)
    : mount_(config.mount), history_(config.history), receiver_(config.receiver, history_) {}

UdpOdometryPoseSource::~UdpOdometryPoseSource() { receiver_.stop(); }

PoseEstimate UdpOdometryPoseSource::lookup(const PoseQuery& query) noexcept {
  const PoseLookup odometry = history_.lookup(query.capture_time_s);
  by_fit_[static_cast<std::size_t>(odometry.fit)].fetch_add(1, std::memory_order_relaxed);
  const Level level = level_for(query.gravity_cam);
  if (level.level_from_camera == nullptr) return record(unavailable(PoseReason::kNoGravity));
  const bool refusing = receiver_.refusing();
  if (!odometry.has_pose()) {
    return record(unavailable(refusing ? PoseReason::kOdometryImplausible : reason_for(odometry.fit)));
  }
  const CameraToMap camera_to_map = compose_camera_to_map(*level.level_from_camera, odometry.pose.position_m,
                                                          heading_rad(odometry.pose.orientation), mount_);
  // The base's odometry went wild: the last plausible pose is held, and said to be.
  if (refusing) return record(pose_estimate(camera_to_map, PoseStatus::kUnreliable, PoseReason::kOdometryImplausible));
  // Odometry problems are named first: they move the map, a held tilt only tips it.
  if (!odometry.trustworthy()) {
    return record(pose_estimate(camera_to_map, PoseStatus::kUnreliable, reason_for(odometry.fit)));
  }
  if (!level.fresh) return record(pose_estimate(camera_to_map, PoseStatus::kUnreliable, PoseReason::kNoGravity));
  return record(pose_estimate(camera_to_map, PoseStatus::kGood, PoseReason::kNone));
}

PoseSourceCounters UdpOdometryPoseSource::counters() const noexcept {
  PoseSourceCounters c = PoseSource::counters();
  c.has_odometry = true;
  for (std::size_t i = 0; i < kPoseFitCount; ++i) c.by_fit[i] = by_fit_[i].load(std::memory_order_relaxed);
  c.history = history_.counters();
  c.receiver = receiver_.counters();
  return c;
}

std::unique_ptr<PoseSource> make_pose_source(const PoseConfig& config, const Intrinsics& intrinsics,
                                             const OdometryConfig& odometry) {
  switch (config.source) {
    case PoseSourceKind::kReplay: return std::make_unique<ReplayPoseSource>();
    case PoseSourceKind::kNone: return std::make_unique<NoPoseSource>();
    case PoseSourceKind::kIcp: return std::make_unique<IcpPoseSource>(odometry, intrinsics, config.mount, nullptr);
    case PoseSourceKind::kIcpUdp: {
      auto prior = std::make_unique<UdpOdometryPoseSource>(udp_source_config(config));
      return std::make_unique<IcpPoseSource>(odometry, intrinsics, config.mount, std::move(prior));
    }
    case PoseSourceKind::kUdp: break;
  }
  return std::make_unique<UdpOdometryPoseSource>(udp_source_config(config));
}

UdpOdometryPoseSourceConfig udp_source_config(const PoseConfig& config) {
  UdpOdometryPoseSourceConfig udp;
  udp.receiver.listen_host = config.udp_listen_host;
  if (config.udp_port < 0 || config.udp_port > 65535) {
    throw std::invalid_argument("PoseConfig: udp_port must be in [0, 65535]");
  }
  udp.receiver.port = static_cast<std::uint16_t>(config.udp_port);
  udp.receiver.max_position_m = config.max_position_m;
  udp.receiver.max_odometry_speed_mps = config.max_odometry_speed_mps;
  udp.receiver.max_odometry_turn_rate_deg_s = config.max_odometry_turn_rate_deg_s;
  udp.history.max_interpolation_gap_s = config.max_interpolation_gap_s;
  udp.history.max_extrapolation_s = config.max_extrapolation_s;
  udp.mount = config.mount;
  return udp;
}

}  // namespace travd::pose
