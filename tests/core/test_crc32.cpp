#include <catch2/catch.hpp>

#include <cstring>
#include <span>
#include <vector>

#include "core/crc32.hpp"
#include "core/little_endian.hpp"

using travd::crc32_ieee;

namespace {

std::span<const std::uint8_t> bytes_of(const char* text) {
  return {reinterpret_cast<const std::uint8_t*>(text), std::strlen(text)};
}

// Reference: shift one bit at a time through the reflected polynomial of
// travd_udp.h / travd_odom.h.
std::uint32_t bitwise_crc(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t byte : bytes) {
    crc ^= byte;
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

std::vector<std::uint8_t> pseudo_random_bytes(std::size_t count) {
  std::vector<std::uint8_t> bytes(count);
  std::uint32_t state = 12345;
  for (auto& byte : bytes) {
    state = state * 1103515245u + 12345u;
    byte = static_cast<std::uint8_t>(state >> 24);
  }
  return bytes;
}

}  // namespace

TEST_CASE("CRC-32/IEEE gives the standard check values", "[core][crc32]") {
  CHECK(crc32_ieee(bytes_of("123456789")) == 0xCBF43926u);
  CHECK(crc32_ieee(bytes_of("")) == 0x00000000u);
  CHECK(crc32_ieee(bytes_of("a")) == 0xE8B7BE43u);
  CHECK(crc32_ieee(bytes_of("The quick brown fox jumps over the lazy dog")) == 0x414FA339u);
  // In pieces = in one go.
  std::uint32_t running = travd::crc32_update(travd::kCrc32Initial, bytes_of("1234"));
  running = travd::crc32_update(running, bytes_of("56789"));
  CHECK(travd::crc32_finish(running) == 0xCBF43926u);
}

TEST_CASE("the table-driven CRC equals the bit-at-a-time definition", "[core][crc32]") {
  const std::vector<std::uint8_t> bytes = pseudo_random_bytes(1000);
  // Every length 0..40 (all tail lengths of the 8-byte loop) and the whole buffer.
  for (std::size_t length = 0; length <= 40; ++length) {
    CHECK(crc32_ieee(std::span(bytes).first(length)) == bitwise_crc(std::span(bytes).first(length)));
  }
  CHECK(crc32_ieee(bytes) == bitwise_crc(bytes));
}

TEST_CASE("a zeroed crc field is summed as four zero bytes, wherever it is", "[core][crc32]") {
  const std::vector<std::uint8_t> bytes = pseudo_random_bytes(100);
  for (const std::size_t offset : {std::size_t{0}, std::size_t{7}, std::size_t{56}, std::size_t{96}}) {
    std::vector<std::uint8_t> zeroed = bytes;
    std::memset(zeroed.data() + offset, 0, 4);
    CHECK(travd::crc32_with_zeroed_field(bytes, offset) == bitwise_crc(zeroed));
  }
}

TEST_CASE("little-endian stores and loads spell the byte order out", "[core]") {
  std::uint8_t bytes[8] = {};
  travd::store_le16(bytes, 0x0102);
  CHECK((bytes[0] == 0x02 && bytes[1] == 0x01));
  CHECK(travd::load_le16(bytes) == 0x0102);
  travd::store_le32(bytes, 0x01020304u);
  CHECK((bytes[0] == 0x04 && bytes[3] == 0x01));
  CHECK(travd::load_le32(bytes) == 0x01020304u);
  travd::store_le64(bytes, 0x0102030405060708ull);
  CHECK((bytes[0] == 0x08 && bytes[7] == 0x01));
  CHECK(travd::load_le64(bytes) == 0x0102030405060708ull);
}
