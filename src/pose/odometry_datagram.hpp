// Encoder and validating decoder of the odometry datagram
// (include/travd/travd_odom.h).
//
// Purpose: one implementation of the wire format, shared by travd's receiver,
// tools/travd-odom-send and the tests, so the three cannot drift apart.
//
// Contract: pure functions (no sockets, no clock), no allocation, no throw.
// decode_odometry() checks, in this order, length, magic, version, header
// size, CRC, flags, finite values, timestamp and quaternion norm, and reports
// the first failure; on kAccepted the message holds host-order values with the
// quaternion normalised. Clock conversion is the receiver's job.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>

#include "travd/travd_odom.h"

namespace travd::pose {

inline constexpr std::size_t kOdometryDatagramBytes = TRAVD_ODOM_DATAGRAM_BYTES;

struct OdometryMessage {
  std::uint32_t sequence = 0;
  std::uint32_t flags = 0;          // TRAVD_ODOM_FLAG_*
  std::uint64_t timestamp_ns = 0;   // clock chosen by flags
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // base -> odometry
};

enum class DecodeResult : std::uint8_t {
  kAccepted,
  kBadLength,      // shorter than a version-1 datagram, or not header_size bytes
  kBadMagic,
  kBadVersion,
  kBadHeaderSize,  // header_size < TRAVD_ODOM_DATAGRAM_BYTES
  kBadCrc,
  kBadFlags,       // unknown flag bits set
  kBadValue,       // non-finite position or orientation
  kBadTimestamp,   // timestamp_ns == 0
  kBadQuaternion,  // norm not within TRAVD_ODOM_QUATERNION_NORM_TOLERANCE of 1
};
[[nodiscard]] const char* to_string(DecodeResult result) noexcept;

// Writes a version-1 datagram (CRC filled in).
void encode_odometry(const OdometryMessage& message, std::span<std::uint8_t, kOdometryDatagramBytes> out) noexcept;

// CRC-32/IEEE of a datagram with its crc32 field taken as zero;
// datagram.size() >= TRAVD_ODOM_DATAGRAM_BYTES.
[[nodiscard]] std::uint32_t odometry_crc(std::span<const std::uint8_t> datagram) noexcept;

[[nodiscard]] DecodeResult decode_odometry(std::span<const std::uint8_t> datagram, OdometryMessage& out) noexcept;

}  // namespace travd::pose
