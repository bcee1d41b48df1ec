// The odometry datagram: byte layout against include/travd/travd_odom.h, a
// lossless round trip, and one rejection per kind.
#include <catch2/catch.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/crc32.hpp"
#include "pose/odometry_datagram.hpp"

using travd::pose::decode_odometry;
using travd::pose::DecodeResult;
using travd::pose::encode_odometry;
using travd::pose::kOdometryDatagramBytes;
using travd::pose::OdometryMessage;

namespace {

OdometryMessage sample_message() {
  OdometryMessage m;
  m.sequence = 0xA1B2C3D4u;
  m.flags = TRAVD_ODOM_FLAG_REALTIME;
  m.timestamp_ns = 1234567890123456789ull;
  m.position_m = {1.5, -2.25, 0.125};
  m.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  return m;
}

std::vector<std::uint8_t> encoded(const OdometryMessage& m) {
  std::vector<std::uint8_t> bytes(kOdometryDatagramBytes);
  encode_odometry(m, std::span<std::uint8_t, kOdometryDatagramBytes>(bytes.data(), kOdometryDatagramBytes));
  return bytes;
}

void put_u16(std::vector<std::uint8_t>& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f64(std::vector<std::uint8_t>& b, std::size_t at, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}
// Recomputes the CRC so a test reaches the check after it.
void reseal(std::vector<std::uint8_t>& b) { put_u32(b, TRAVD_ODOM_CRC32_OFFSET, travd::pose::odometry_crc(b)); }

DecodeResult decode(const std::vector<std::uint8_t>& b) {
  OdometryMessage out;
  return decode_odometry(b, out);
}

}  // namespace

TEST_CASE("encode then decode gives the message back bit for bit", "[odometry_datagram]") {
  const OdometryMessage m = sample_message();
  const auto bytes = encoded(m);
  OdometryMessage out;
  REQUIRE(decode_odometry(bytes, out) == DecodeResult::kAccepted);
  CHECK(out.sequence == m.sequence);
  CHECK(out.flags == m.flags);
  CHECK(out.timestamp_ns == m.timestamp_ns);
  CHECK(out.position_m == m.position_m);
  CHECK(out.orientation.coeffs().isApprox(m.orientation.coeffs(), 1e-15));
}

TEST_CASE("the bytes are the C header's struct on a little-endian host", "[odometry_datagram]") {
  static_assert(std::endian::native == std::endian::little, "this overlay check assumes a little-endian host");
  const OdometryMessage m = sample_message();
  const auto bytes = encoded(m);
  travd_odom_datagram wire{};
  std::memcpy(&wire, bytes.data(), sizeof(wire));
  CHECK(wire.magic == TRAVD_ODOM_MAGIC);
  CHECK(std::memcmp(bytes.data(), "TVOD", 4) == 0);
  CHECK(wire.version == TRAVD_ODOM_VERSION);
  CHECK(wire.header_size == TRAVD_ODOM_DATAGRAM_BYTES);
  CHECK(wire.sequence == m.sequence);
  CHECK(wire.flags == m.flags);
  CHECK(wire.timestamp_ns == m.timestamp_ns);
  CHECK(wire.position_x_m == 1.5);
  CHECK(wire.position_y_m == -2.25);
  CHECK(wire.position_z_m == 0.125);
  CHECK(wire.orientation_w == m.orientation.w());
  CHECK(wire.orientation_x == m.orientation.x());
  CHECK(wire.orientation_y == m.orientation.y());
  CHECK(wire.orientation_z == m.orientation.z());
  CHECK(wire.reserved == 0);
  // CRC-32/IEEE over the datagram with the crc field zeroed.
  std::vector<std::uint8_t> zeroed = bytes;
  put_u32(zeroed, TRAVD_ODOM_CRC32_OFFSET, 0);
  CHECK(wire.crc32 == travd::crc32_ieee(zeroed));
}

TEST_CASE("every defect is rejected with its own reason", "[odometry_datagram]") {
  const auto good = encoded(sample_message());
  REQUIRE(decode(good) == DecodeResult::kAccepted);

  SECTION("too short") {
    auto b = good;
    b.pop_back();
    CHECK(decode(b) == DecodeResult::kBadLength);
    CHECK(decode({}) == DecodeResult::kBadLength);
  }
  SECTION("longer than header_size says") {
    auto b = good;
    b.push_back(0);
    CHECK(decode(b) == DecodeResult::kBadLength);
  }
  SECTION("magic") {
    auto b = good;
    b[3] = 'X';
    reseal(b);
    CHECK(decode(b) == DecodeResult::kBadMagic);
  }
  SECTION("version") {
    auto b = good;
    put_u16(b, 4, 2);
    reseal(b);
    CHECK(decode(b) == DecodeResult::kBadVersion);
  }
  SECTION("header size below version 1") {
    auto b = good;
    put_u16(b, 6, 80);
    reseal(b);
    CHECK(decode(b) == DecodeResult::kBadHeaderSize);
  }
  SECTION("CRC") {
    auto b = good;
    b[30] ^= 0x01;  // one bit of position_x
    CHECK(decode(b) == DecodeResult::kBadCrc);
    auto c = good;
    c[TRAVD_ODOM_CRC32_OFFSET] ^= 0x80;
    CHECK(decode(c) == DecodeResult::kBadCrc);
  }
  SECTION("unknown flag") {
    auto b = good;
    put_u32(b, 12, TRAVD_ODOM_FLAG_REALTIME | 0x4u);
    reseal(b);
    CHECK(decode(b) == DecodeResult::kBadFlags);
  }
  SECTION("non-finite position or orientation") {
    auto b = good;
    put_f64(b, 32, std::numeric_limits<double>::quiet_NaN());
    reseal(b);
    CHECK(decode(b) == DecodeResult::kBadValue);
    auto c = good;
    put_f64(c, 56, std::numeric_limits<double>::infinity());
    reseal(c);
    CHECK(decode(c) == DecodeResult::kBadValue);
  }
  SECTION("zero timestamp") {
    OdometryMessage m = sample_message();
    m.timestamp_ns = 0;
    CHECK(decode(encoded(m)) == DecodeResult::kBadTimestamp);
  }
  SECTION("quaternion far from unit length") {
    OdometryMessage m = sample_message();
    m.orientation.coeffs() *= 1.02;
    CHECK(decode(encoded(m)) == DecodeResult::kBadQuaternion);
    m.orientation.coeffs().setZero();
    CHECK(decode(encoded(m)) == DecodeResult::kBadQuaternion);
  }
}

TEST_CASE("a nearly unit quaternion is accepted and normalised", "[odometry_datagram]") {
  OdometryMessage m = sample_message();
  m.orientation.coeffs() *= 1.005;
  OdometryMessage out;
  REQUIRE(decode_odometry(encoded(m), out) == DecodeResult::kAccepted);
  CHECK(out.orientation.norm() == Approx(1.0).margin(1e-15));
  CHECK(out.orientation.coeffs().isApprox(sample_message().orientation.coeffs(), 1e-12));
}

TEST_CASE("a longer header from a newer sender is accepted", "[odometry_datagram]") {
  auto b = encoded(sample_message());
  b.resize(kOdometryDatagramBytes + 8, 0xEE);
  put_u16(b, 6, static_cast<std::uint16_t>(kOdometryDatagramBytes + 8));
  reseal(b);
  OdometryMessage out;
  REQUIRE(decode_odometry(b, out) == DecodeResult::kAccepted);
  CHECK(out.position_m == sample_message().position_m);
  // The appended bytes are covered by the CRC.
  b.back() ^= 1;
  CHECK(decode(b) == DecodeResult::kBadCrc);
}

TEST_CASE("decode results have status names", "[odometry_datagram]") {
  CHECK(std::string(travd::pose::to_string(DecodeResult::kBadCrc)) == "crc_failure");
  CHECK(std::string(travd::pose::to_string(DecodeResult::kBadQuaternion)) == "bad_quaternion");
}
