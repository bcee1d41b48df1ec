// Gravity direction from an Xsens MTi-600 IMU's CAN output: frame decoding and
// a gravity estimator, both pure (no sockets, no clock, no threads).
//
// Contract:
//  - XsensCanDecoder turns one classic CAN frame into a tagged XsensMessage.
//    Wrong lengths, remote frames and unknown identifiers come back as
//    XsensMalformed / XsensUnknownId and are counted; decode() never throws
//    and never allocates.
//  - GravityEstimator takes decoded messages plus the time the caller received
//    them (any monotonic clock, seconds) and yields gravity in the CAMERA
//    optical frame (x right, y down, z forward), pointing down, in m/s^2.
//    It prefers the IMU's orientation quaternion; without a usable one it
//    falls back to low-pass filtered acceleration (gravity = -specific force).
//    When no gravity-bearing message (quaternion or acceleration) arrived for
//    longer than stale_after_s the estimate is flagged stale and the caller
//    must treat the map as degraded.
//  - Invalid configuration is rejected at construction with InputError
//    naming the offending key.
//
// Wire format (Xsens "MTi 600-series MT CAN Protocol", MT1604P rev. A, sec. 6):
// standard 11-bit identifiers, payload fields big-endian, int16 two's
// complement unless noted. Defaults below are the document's default IDs.
//  - 0x034 Acceleration  6 bytes: x, y, z int16, 2^-8 m/s^2 per LSB.
//  - 0x021 Quaternion    8 bytes: w, x, y, z int16, 1/(2^15-1) per LSB. The
//    estimator normalises, so 2^-15 versus 1/32767 only changes the norm.
//    The quaternion rotates sensor-frame vectors into the world frame
//    (ENU by default on the MTi, hence world gravity (0, 0, -g)).
//  - 0x005 SampleTime    4 bytes: uint32 counter, 1 us per tick (the document
//    names the field SampleTimeUs; one third-party driver reads it as
//    100 us ticks, so the tick length is configurable).
//  - 0x011 StatusWord    4 bytes: uint32 bit field; bit 1 = FilterValid,
//    bits 8..10 = accelerometer x/y/z clipping.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <variant>

namespace travd {

// One classic CAN frame as it came off the bus, independent of Linux headers.
struct CanFrame {
  std::uint32_t id = 0;          // 11-bit (standard) or 29-bit (extended) identifier
  bool extended_id = false;
  bool remote_request = false;   // RTR frames carry no payload
  std::uint8_t length_bytes = 0; // DLC, 0..8
  std::array<std::uint8_t, 8> data{};
};

struct XsensCanConfig {
  std::uint32_t acceleration_id = 0x034;
  std::uint32_t quaternion_id = 0x021;
  std::uint32_t sample_time_id = 0x005;
  std::uint32_t status_word_id = 0x011;
  double acceleration_mps2_per_lsb = 1.0 / 256.0;
  double quaternion_per_lsb = 1.0 / 32767.0;
  double sample_time_s_per_tick = 1e-6;
};

struct XsensAcceleration {
  Eigen::Vector3d specific_force_mps2 = Eigen::Vector3d::Zero();  // IMU frame; +g up at rest
};
struct XsensQuaternion {
  // Rotation taking IMU-frame vectors into the world frame, as sent
  // (not normalised: the estimator checks and normalises).
  Eigen::Quaterniond imu_to_world = Eigen::Quaterniond::Identity();
};
struct XsensSampleTime {
  std::uint32_t ticks = 0;
  double sample_time_s = 0.0;
};
struct XsensStatusWord {
  std::uint32_t bits = 0;
  [[nodiscard]] bool filter_valid() const { return (bits & (1u << 1)) != 0; }
  [[nodiscard]] bool accelerometer_clipping() const { return (bits & (0x7u << 8)) != 0; }
};
enum class MalformedReason : std::uint8_t { kWrongLength, kRemoteFrame };
struct XsensMalformed {
  std::uint32_t id = 0;
  MalformedReason reason = MalformedReason::kWrongLength;
  std::uint8_t length_bytes = 0;
};
struct XsensUnknownId {
  std::uint32_t id = 0;
  bool extended_id = false;
};

using XsensMessage = std::variant<XsensAcceleration, XsensQuaternion, XsensSampleTime, XsensStatusWord,
                                  XsensMalformed, XsensUnknownId>;

struct XsensCanCounters {
  std::uint64_t acceleration_frames = 0;
  std::uint64_t quaternion_frames = 0;
  std::uint64_t sample_time_frames = 0;
  std::uint64_t status_word_frames = 0;
  std::uint64_t malformed_frames = 0;
  std::uint64_t unknown_id_frames = 0;
};

class XsensCanDecoder {
 public:
  // Throws InputError when ids are not distinct 11-bit values or scales are not positive.
  explicit XsensCanDecoder(const XsensCanConfig& config = {});

  XsensMessage decode(const CanFrame& frame) noexcept;

  [[nodiscard]] const XsensCanCounters& counters() const { return counters_; }
  [[nodiscard]] const XsensCanConfig& config() const { return config_; }

 private:
  XsensCanConfig config_;
  XsensCanCounters counters_;
};

// Encoders for simulators and tests: the inverse of decode() (values saturate
// at the int16 range).
CanFrame encode_xsens_acceleration(const XsensCanConfig& config, const Eigen::Vector3d& specific_force_mps2);
CanFrame encode_xsens_quaternion(const XsensCanConfig& config, const Eigen::Quaterniond& imu_to_world);
CanFrame encode_xsens_sample_time(const XsensCanConfig& config, std::uint32_t ticks);
CanFrame encode_xsens_status_word(const XsensCanConfig& config, std::uint32_t bits);

struct GravityEstimatorConfig {
  // Rotation taking IMU-frame vectors into the camera optical frame.
  Eigen::Matrix3d imu_to_camera_rotation = Eigen::Matrix3d::Identity();
  // Gravity in the world frame the quaternion maps into (MTi default ENU).
  Eigen::Vector3d world_gravity_mps2 = Eigen::Vector3d(0.0, 0.0, -9.81);
  double acceleration_time_constant_s = 0.5;
  // No quaternion or acceleration for longer than this -> stale. Also the
  // longest a quaternion is preferred over fresher acceleration.
  double stale_after_s = 0.5;
  // Ignore quaternions while the last StatusWord says the orientation filter
  // is not valid (a missing StatusWord counts as valid).
  bool require_filter_valid = true;
  // Quaternions whose norm is further than this from 1 are rejected.
  double quaternion_norm_tolerance = 0.1;
};

enum class GravitySource : std::uint8_t { kNone, kOrientation, kAcceleration };

struct GravityEstimate {
  // Points down, camera optical frame. NaN while no message was ever used.
  Eigen::Vector3d gravity_cam_mps2 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  GravitySource source = GravitySource::kNone;
  bool stale = true;
  // Time since the message the estimate comes from (infinity when none).
  double age_s = std::numeric_limits<double>::infinity();
  // source == kOrientation: the camera's orientation in the IMU's world frame
  // (the Xsens filter's quaternion through the mount), so consecutive frames
  // give the depth odometry a rotation prior. Identity otherwise; then unused.
  Eigen::Quaterniond camera_to_world = Eigen::Quaterniond::Identity();
};

struct GravityEstimatorCounters {
  std::uint64_t quaternions_used = 0;
  std::uint64_t quaternions_rejected = 0;  // bad norm
  std::uint64_t accelerations_used = 0;
  std::uint64_t filter_invalid_status_words = 0;
};

class GravityEstimator {
 public:
  // Throws InputError naming the key when the config is unusable.
  explicit GravityEstimator(const GravityEstimatorConfig& config = {});

  void update(const XsensMessage& message, double receive_time_s) noexcept;

  // Estimate as seen at now_s (same clock as the receive times).
  [[nodiscard]] GravityEstimate estimate(double now_s) const noexcept;

  [[nodiscard]] const GravityEstimatorCounters& counters() const { return counters_; }
  // Last SampleTime seen (device clock), NaN when none.
  [[nodiscard]] double last_sample_time_s() const { return last_sample_time_s_; }
  [[nodiscard]] const GravityEstimatorConfig& config() const { return config_; }

 private:
  void update_acceleration(const XsensAcceleration& message, double receive_time_s);
  void update_quaternion(const XsensQuaternion& message, double receive_time_s);

  GravityEstimatorConfig config_;
  GravityEstimatorCounters counters_;
  Eigen::Vector3d gravity_from_orientation_cam_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond camera_to_world_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d filtered_specific_force_imu_mps2_ = Eigen::Vector3d::Zero();
  double last_quaternion_time_s_ = -std::numeric_limits<double>::infinity();
  double last_acceleration_time_s_ = -std::numeric_limits<double>::infinity();
  double last_sample_time_s_ = std::numeric_limits<double>::quiet_NaN();
  bool have_quaternion_ = false;
  bool have_acceleration_ = false;
  bool filter_valid_ = true;
};

// Angle between two vectors in degrees (NaN when either is zero or non-finite);
// for checking gravity estimates.
double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace travd
