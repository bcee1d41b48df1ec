#include "core/crc32.hpp"

#include <array>

#include "core/little_endian.hpp"

namespace travd {
namespace {

constexpr std::uint32_t kReflectedPolynomial = 0xEDB88320u;

// Slicing-by-8: table[k][b] is the CRC contribution of byte b followed by k
// zero bytes, so eight input bytes cost eight independent look-ups instead of
// a chain of eight dependent ones (a 200x200 UDP window is 160 kB per update).
using Crc32Tables = std::array<std::array<std::uint32_t, 256>, 8>;
constexpr Crc32Tables make_tables() {
  Crc32Tables tables{};
  for (std::uint32_t byte = 0; byte < 256; ++byte) {
    std::uint32_t value = byte;
    for (int bit = 0; bit < 8; ++bit) value = (value & 1u) != 0 ? (value >> 1) ^ kReflectedPolynomial : value >> 1;
    tables[0][byte] = value;
  }
  for (std::size_t k = 1; k < tables.size(); ++k) {
    for (std::size_t byte = 0; byte < 256; ++byte) {
      const std::uint32_t previous = tables[k - 1][byte];
      tables[k][byte] = (previous >> 8) ^ tables[0][previous & 0xFFu];
    }
  }
  return tables;
}
constexpr Crc32Tables kTables = make_tables();

}  // namespace

std::uint32_t crc32_update(std::uint32_t running, std::span<const std::uint8_t> bytes) noexcept {
  const auto& t = kTables;
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  for (; left >= 8; left -= 8, p += 8) {
    const std::uint32_t low = running ^ load_le32(p);
    const std::uint32_t high = load_le32(p + 4);
    running = t[7][low & 0xFFu] ^ t[6][(low >> 8) & 0xFFu] ^ t[5][(low >> 16) & 0xFFu] ^ t[4][low >> 24] ^
              t[3][high & 0xFFu] ^ t[2][(high >> 8) & 0xFFu] ^ t[1][(high >> 16) & 0xFFu] ^ t[0][high >> 24];
  }
  for (; left > 0; --left, ++p) running = t[0][(running ^ *p) & 0xFFu] ^ (running >> 8);
  return running;
}

std::uint32_t crc32_ieee(std::span<const std::uint8_t> bytes) noexcept {
  return crc32_finish(crc32_update(kCrc32Initial, bytes));
}

std::uint32_t crc32_with_zeroed_field(std::span<const std::uint8_t> bytes, std::size_t field_offset) noexcept {
  static constexpr std::array<std::uint8_t, 4> kZeroField{};
  std::uint32_t running = crc32_update(kCrc32Initial, bytes.first(field_offset));
  running = crc32_update(running, kZeroField);
  running = crc32_update(running, bytes.subspan(field_offset + kZeroField.size()));
  return crc32_finish(running);
}

}  // namespace travd
