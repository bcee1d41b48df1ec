// Where each depth frame's camera pose comes from.
//
// Purpose: the map needs the camera's pose for every frame. PoseSource is what
// the daemon's label thread asks, once per frame; the implementations are the
// replay's ground truth, the robot base's odometry over UDP, and none (a robot
// standing still, or a map in the camera's own gravity-aligned frame). A
// built-in depth odometry can be added later as one more implementation.
//
// Contract:
// - lookup() is called from ONE thread (the label thread), is noexcept, takes
//   no lock and allocates nothing, so it may run on a SCHED_FIFO thread.
// - It always answers. status kGood: use the pose. kUnreliable: a best guess
//   (a held or stale pose, or tilt from an earlier frame); the daemon fuses
//   or drops it by policy and reports "pose_unreliable" with the reason.
//   kUnavailable: no pose can be formed at all; camera_to_map is the identity
//   and the frame must not be fused.
// - counters() may be called from any thread (atomics).
// - start()/stop() bracket sources that own a thread (UDP); the others ignore
//   them. The UDP source's constructor binds its socket and throws
//   InputError "host:port: ..." on failure; start() throws std::system_error
//   only if no thread can be created.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "core/enum_names.hpp"
#include "core/types.hpp"
#include "odometry/odometry_config.hpp"
#include "pose/camera_pose.hpp"
#include "pose/pose_history.hpp"
#include "pose/udp_odometry.hpp"

namespace travd::pose {

// What the label thread knows about a frame.
struct PoseQuery {
  double capture_time_s = 0.0;                // CLOCK_MONOTONIC (replay: the sequence's time line)
  std::optional<Eigen::Vector3d> gravity_cam;  // camera frame, pointing down
  std::optional<CameraToMap> ground_truth_camera_to_map;  // replay only
  // The camera's orientation from the IMU's orientation filter (its own world
  // frame, any heading), when fresh: the depth odometry takes the rotation
  // between consecutive frames as its rotation prior.
  std::optional<Eigen::Quaterniond> imu_camera_to_world;
  // The frame's points and normals (the normals stage's output): what the
  // depth odometry registers. Valid for the call only.
  const NormalImage* normals = nullptr;
};

enum class PoseStatus : std::uint8_t { kGood, kUnreliable, kUnavailable };

enum class PoseReason : std::uint8_t {
  kNone,
  kNoGroundTruth,       // replay frame without a ground-truth pose
  kNoGravity,           // no usable gravity on this frame (tilt held, or none at all)
  kOdometryEmpty,       // no odometry received yet
  kOdometryTooOld,      // frame older than the odometry kept
  kOdometryTooNew,      // odometry stopped or lags more than max_extrapolation_s
  kOdometryGap,         // odometry samples around the frame too far apart
  kOdometryContended,   // the odometry writer kept interrupting the read
  kIcpDegenerate,       // depth odometry: some directions unobserved, taken from the prior / constant velocity
  kIcpLost,             // depth odometry lost track: the frame is not fused, the model restarts at the prediction
  kIcpNoStart,          // depth odometry has no start pose yet (no gravity, no prior)
  kOdometryImplausible,  // the newest odometry datagram was refused as implausible (position, speed, turn rate)
};
inline constexpr std::size_t kPoseReasonCount = 12;
[[nodiscard]] const char* to_string(PoseStatus status) noexcept;
[[nodiscard]] const char* to_string(PoseReason reason) noexcept;

struct PoseEstimate {
  CameraToMap camera_to_map = CameraToMap::Identity();
  PoseStatus status = PoseStatus::kUnavailable;
  PoseReason reason = PoseReason::kNone;
  // Depth odometry: the camera-frame twist axes it could not observe
  // (WeakAxis bits, odometry_types.hpp); 0 from the other sources.
  std::uint8_t weak_axes = 0;
  [[nodiscard]] bool usable() const noexcept { return status != PoseStatus::kUnavailable; }
};

[[nodiscard]] inline PoseEstimate pose_estimate(const CameraToMap& camera_to_map, PoseStatus status,
                                                PoseReason reason) noexcept {
  PoseEstimate e;
  e.camera_to_map = camera_to_map;
  e.status = status;
  e.reason = reason;
  return e;
}

inline constexpr std::size_t kPoseFitCount = 7;

// What the depth odometry did (pose source "icp" / "icp+udp").
struct IcpCounters {
  std::uint64_t frames = 0;
  std::uint64_t good = 0;  // incl. the initialising first frame
  std::uint64_t degenerate = 0;
  std::uint64_t lost = 0;
  std::uint64_t keyframes = 0;
  std::uint64_t prior_used = 0;  // frames with a motion prior from the UDP odometry
  std::uint64_t rotation_prior_used = 0;  // frames with only the IMU's rotation as prior
  // The latest frame:
  double inlier_share = 0.0;
  double rms_residual_m = 0.0;
  std::uint8_t weak_mask = 0;  // odometry/odometry_types.hpp WeakAxis bits
};

struct PoseSourceCounters {
  std::uint64_t lookups = 0;
  std::uint64_t good = 0;
  std::uint64_t unreliable = 0;
  std::uint64_t unavailable = 0;
  std::array<std::uint64_t, kPoseReasonCount> by_reason{};  // index = PoseReason
  // UDP source only (has_odometry):
  bool has_odometry = false;
  std::array<std::uint64_t, kPoseFitCount> by_fit{};  // index = PoseFit, one per lookup
  PoseHistoryCounters history;
  OdometryReceiverCounters receiver;
  // Depth odometry only (has_icp):
  bool has_icp = false;
  IcpCounters icp;
};

class PoseSource {
 public:
  virtual ~PoseSource() = default;
  PoseSource(const PoseSource&) = delete;
  PoseSource& operator=(const PoseSource&) = delete;

  [[nodiscard]] virtual const char* name() const noexcept = 0;
  virtual void start() {}
  virtual void stop() noexcept {}
  [[nodiscard]] virtual PoseEstimate lookup(const PoseQuery& query) noexcept = 0;
  [[nodiscard]] virtual PoseSourceCounters counters() const noexcept;

 protected:
  PoseSource() = default;
  // Counts an answer and hands it back, so every lookup path is counted once.
  PoseEstimate record(const PoseEstimate& estimate) noexcept;

  // The tilt of the newest frame that had usable gravity: frames without
  // gravity (an IMU hiccup) keep it and are flagged unreliable.
  struct Level {
    const Eigen::Matrix3d* level_from_camera = nullptr;  // nullptr: never had gravity
    bool fresh = false;                                  // from this frame
  };
  Level level_for(const std::optional<Eigen::Vector3d>& gravity_cam) noexcept;

 private:
  std::atomic<std::uint64_t> lookups_{0}, good_{0}, unreliable_{0}, unavailable_{0};
  std::array<std::atomic<std::uint64_t>, kPoseReasonCount> by_reason_{};
  bool have_level_ = false;
  Eigen::Matrix3d level_from_camera_ = Eigen::Matrix3d::Identity();
};

// The replay's ground truth, used as is. A frame without it is unreliable:
// the last ground-truth position and heading are held, with this frame's
// tilt when it has gravity.
class ReplayPoseSource final : public PoseSource {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "replay"; }
  [[nodiscard]] PoseEstimate lookup(const PoseQuery& query) noexcept override;

 private:
  bool have_last_ = false;
  CameraToMap last_ = CameraToMap::Identity();
};

// Camera at the origin, map = the camera's gravity-aligned frame (x = the
// camera's horizontal forward, which for a camera that never turns is the
// first frame's heading). Needs gravity.
class NoPoseSource final : public PoseSource {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "none"; }
  [[nodiscard]] PoseEstimate lookup(const PoseQuery& query) noexcept override;
};

struct UdpOdometryPoseSourceConfig {
  UdpOdometryConfig receiver;
  PoseHistoryConfig history;
  CameraMount mount;
};

// Gravity for the tilt, the base's odometry (interpolated to the frame time)
// for position and heading, the mount in between (camera_pose.hpp).
// Odometry extrapolated within max_extrapolation_s is kGood (a frame is
// usually newer than the last odometry sample by up to one odometry period);
// counters().by_fit shows how often that happens. Outside the limits the
// nearest odometry sample is held and the answer is kUnreliable with the
// reason; with no odometry or no gravity ever, kUnavailable. While the
// receiver refuses implausible datagrams (refusing()), the held pose is
// kUnreliable with kOdometryImplausible (kUnavailable when none was ever
// accepted): the map says why it stopped following the base.
class UdpOdometryPoseSource final : public PoseSource {
 public:
  explicit UdpOdometryPoseSource(const UdpOdometryPoseSourceConfig& config);
  ~UdpOdometryPoseSource() override;

  [[nodiscard]] const char* name() const noexcept override { return "udp"; }
  void start() override { receiver_.start(); }
  void stop() noexcept override { receiver_.stop(); }
  [[nodiscard]] PoseEstimate lookup(const PoseQuery& query) noexcept override;
  [[nodiscard]] PoseSourceCounters counters() const noexcept override;

  [[nodiscard]] const UdpOdometryReceiver& receiver() const noexcept { return receiver_; }
  [[nodiscard]] const PoseHistory& history() const noexcept { return history_; }

 private:
  CameraMount mount_;
  PoseHistory history_;
  UdpOdometryReceiver receiver_;
  std::array<std::atomic<std::uint64_t>, kPoseFitCount> by_fit_{};
};

// The [pose] config table (src/config reads it into this struct directly).
// "icp": travd's own depth odometry (pose/icp_pose_source.hpp); "icp+udp":
// the same, refining the base's odometry over UDP (its motion the prior).
enum class PoseSourceKind : std::uint8_t { kReplay, kUdp, kNone, kIcp, kIcpUdp };
constexpr std::array<EnumName<PoseSourceKind>, 5> enum_names(PoseSourceKind) {
  return {{{PoseSourceKind::kReplay, "replay"},
           {PoseSourceKind::kUdp, "udp"},
           {PoseSourceKind::kNone, "none"},
           {PoseSourceKind::kIcp, "icp"},
           {PoseSourceKind::kIcpUdp, "icp+udp"}}};
}

struct PoseConfig {
  PoseSourceKind source = PoseSourceKind::kReplay;
  std::string udp_listen_host = "127.0.0.1";
  int udp_port = TRAVD_ODOM_DEFAULT_PORT;  // 0 = any free port (tests)
  double max_interpolation_gap_s = 0.2;
  double max_extrapolation_s = 0.1;
  // The odometry plausibility gate (pose/udp_odometry.hpp): a datagram with
  // a coordinate beyond max_position_m, or moving the base faster than
  // max_odometry_speed_mps / turning it faster than max_odometry_turn_rate_deg_s
  // since the newest accepted one, is refused and the frames flagged.
  double max_position_m = 10000.0;
  double max_odometry_speed_mps = 5.0;
  double max_odometry_turn_rate_deg_s = 360.0;
  // Where the camera sits on the base ("udp" uses all of it; "none" lifts
  // the map by camera_z_m so the floor is at z = 0; "replay" none of it).
  CameraMount mount;
  // What the mount allows; gravity outside it is not used and the frame is
  // flagged pose_unreliable.
  MountLimits mount_limits;
};

// The UDP odometry source's part of the [pose] config.
[[nodiscard]] UdpOdometryPoseSourceConfig udp_source_config(const PoseConfig& config);

// Builds the configured source (not started). Throws InputError for the UDP
// source's socket, std::invalid_argument for impossible history limits or an
// odometry config out of range. intrinsics and odometry serve "icp" and
// "icp+udp" only.
[[nodiscard]] std::unique_ptr<PoseSource> make_pose_source(const PoseConfig& config,
                                                           const Intrinsics& intrinsics = {},
                                                           const OdometryConfig& odometry = {});

}  // namespace travd::pose
