// Fuzz target: the odometry datagram decoder (pose/odometry_datagram:
// decode_odometry), as a hostile or broken process on the network sends it.
//
// Input: one flag byte, then the datagram. Flag bit 0 set: the harness writes
// the right CRC into the datagram first, so the fuzzer gets past the CRC to
// the checks behind it (a random CRC passes once in 2^32).
// Properties: decode never crashes; an accepted message has known flags, a
// non-zero timestamp, finite values and a unit quaternion, and encodes back to
// a datagram that decodes to the same message.
#include <cmath>
#include <cstring>
#include <vector>

#include "fuzz_support.hpp"
#include "pose/odometry_datagram.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd::pose;
  if (size < 1) return 0;
  const bool fix_crc = (data[0] & 1u) != 0;
  std::vector<std::uint8_t> datagram(data + 1, data + size);
  if (fix_crc && datagram.size() >= kOdometryDatagramBytes) {
    const std::uint32_t crc = odometry_crc(datagram);
    for (std::size_t i = 0; i < 4; ++i) datagram[TRAVD_ODOM_CRC32_OFFSET + i] = static_cast<std::uint8_t>(crc >> (8u * i));
  }
  OdometryMessage message;
  const DecodeResult result = decode_odometry(datagram, message);
  FUZZ_CHECK(to_string(result) != nullptr);
  if (result != DecodeResult::kAccepted) return 0;
  FUZZ_CHECK((message.flags & ~static_cast<std::uint32_t>(TRAVD_ODOM_KNOWN_FLAGS)) == 0);
  FUZZ_CHECK(message.timestamp_ns != 0);
  FUZZ_CHECK(message.position_m.allFinite() && message.orientation.coeffs().allFinite());
  FUZZ_CHECK(std::abs(message.orientation.norm() - 1.0) < 1e-9);

  std::array<std::uint8_t, kOdometryDatagramBytes> again{};
  encode_odometry(message, again);
  OdometryMessage decoded;
  FUZZ_CHECK(decode_odometry(again, decoded) == DecodeResult::kAccepted);
  FUZZ_CHECK(decoded.sequence == message.sequence && decoded.flags == message.flags &&
             decoded.timestamp_ns == message.timestamp_ns && decoded.position_m == message.position_m);
  FUZZ_CHECK((decoded.orientation.coeffs() - message.orientation.coeffs()).norm() < 1e-12);
  return 0;
}
