#include "pose/odometry_datagram.hpp"

#include <bit>
#include <cmath>

#include "core/crc32.hpp"
#include "core/little_endian.hpp"

namespace travd::pose {
namespace {

// Explicit byte order (core/little_endian.hpp), so the wire does not depend
// on the host's.
void store_f64(std::uint8_t* out, double value) noexcept { store_le64(out, std::bit_cast<std::uint64_t>(value)); }
double load_f64(const std::uint8_t* in) noexcept { return std::bit_cast<double>(load_le64(in)); }

// Offsets of travd_odom.h, named once here.
constexpr std::size_t kMagicAt = 0, kVersionAt = 4, kHeaderSizeAt = 6, kSequenceAt = 8, kFlagsAt = 12,
                      kTimestampAt = 16, kPositionAt = 24, kOrientationAt = 48, kCrcAt = TRAVD_ODOM_CRC32_OFFSET,
                      kReservedAt = 84;

}  // namespace

const char* to_string(DecodeResult result) noexcept {
  switch (result) {
    case DecodeResult::kAccepted: return "accepted";
    case DecodeResult::kBadLength: return "bad_length";
    case DecodeResult::kBadMagic: return "bad_magic";
    case DecodeResult::kBadVersion: return "bad_version";
    case DecodeResult::kBadHeaderSize: return "bad_header_size";
    case DecodeResult::kBadCrc: return "crc_failure";
    case DecodeResult::kBadFlags: return "bad_flags";
    case DecodeResult::kBadValue: return "bad_value";
    case DecodeResult::kBadTimestamp: return "bad_timestamp";
    case DecodeResult::kBadQuaternion: return "bad_quaternion";
  }
  return "unknown";
}

std::uint32_t odometry_crc(std::span<const std::uint8_t> datagram) noexcept {
  return crc32_with_zeroed_field(datagram, kCrcAt);
}

void encode_odometry(const OdometryMessage& message, std::span<std::uint8_t, kOdometryDatagramBytes> out) noexcept {
  std::uint8_t* p = out.data();
  store_le32(p + kMagicAt, TRAVD_ODOM_MAGIC);
  store_le16(p + kVersionAt, TRAVD_ODOM_VERSION);
  store_le16(p + kHeaderSizeAt, TRAVD_ODOM_DATAGRAM_BYTES);
  store_le32(p + kSequenceAt, message.sequence);
  store_le32(p + kFlagsAt, message.flags);
  store_le64(p + kTimestampAt, message.timestamp_ns);
  for (int i = 0; i < 3; ++i) store_f64(p + kPositionAt + 8 * static_cast<std::size_t>(i), message.position_m[i]);
  store_f64(p + kOrientationAt + 0, message.orientation.w());
  store_f64(p + kOrientationAt + 8, message.orientation.x());
  store_f64(p + kOrientationAt + 16, message.orientation.y());
  store_f64(p + kOrientationAt + 24, message.orientation.z());
  store_le32(p + kCrcAt, 0);
  store_le32(p + kReservedAt, 0);
  store_le32(p + kCrcAt, odometry_crc(out));
}

DecodeResult decode_odometry(std::span<const std::uint8_t> datagram, OdometryMessage& out) noexcept {
  if (datagram.size() < kOdometryDatagramBytes) return DecodeResult::kBadLength;
  const std::uint8_t* p = datagram.data();
  if (load_le32(p + kMagicAt) != TRAVD_ODOM_MAGIC) return DecodeResult::kBadMagic;
  if (load_le16(p + kVersionAt) != TRAVD_ODOM_VERSION) return DecodeResult::kBadVersion;
  const std::uint16_t header_size = load_le16(p + kHeaderSizeAt);
  if (header_size < kOdometryDatagramBytes) return DecodeResult::kBadHeaderSize;
  if (datagram.size() != header_size) return DecodeResult::kBadLength;
  if (load_le32(p + kCrcAt) != odometry_crc(datagram)) return DecodeResult::kBadCrc;

  OdometryMessage message;
  message.sequence = load_le32(p + kSequenceAt);
  message.flags = load_le32(p + kFlagsAt);
  if ((message.flags & ~static_cast<std::uint32_t>(TRAVD_ODOM_KNOWN_FLAGS)) != 0) return DecodeResult::kBadFlags;
  message.timestamp_ns = load_le64(p + kTimestampAt);
  for (int i = 0; i < 3; ++i) message.position_m[i] = load_f64(p + kPositionAt + 8 * static_cast<std::size_t>(i));
  message.orientation = Eigen::Quaterniond(load_f64(p + kOrientationAt), load_f64(p + kOrientationAt + 8),
                                           load_f64(p + kOrientationAt + 16), load_f64(p + kOrientationAt + 24));
  if (!message.position_m.allFinite() || !message.orientation.coeffs().allFinite()) return DecodeResult::kBadValue;
  if (message.timestamp_ns == 0) return DecodeResult::kBadTimestamp;
  const double norm = message.orientation.norm();
  if (!(std::abs(norm - 1.0) <= TRAVD_ODOM_QUATERNION_NORM_TOLERANCE)) return DecodeResult::kBadQuaternion;
  message.orientation.coeffs() /= norm;
  out = message;
  return DecodeResult::kAccepted;
}

}  // namespace travd::pose
