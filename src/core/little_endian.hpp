// Little-endian stores and loads of unsigned integers at a byte pointer.
//
// Purpose: the wire formats travd speaks (include/travd/travd_udp.h,
// travd_odom.h) are little-endian whatever the host; these spell the byte
// order out so encoders and decoders never depend on the host's or on
// alignment.
//
// Contract: pure, no allocation; `out` / `in` point at least sizeof(value)
// bytes, any alignment.
#pragma once

#include <cstdint>

namespace travd {

inline void store_le16(std::uint8_t* out, std::uint16_t value) noexcept {
  out[0] = static_cast<std::uint8_t>(value);
  out[1] = static_cast<std::uint8_t>(value >> 8);
}
inline void store_le32(std::uint8_t* out, std::uint32_t value) noexcept {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
inline void store_le64(std::uint8_t* out, std::uint64_t value) noexcept {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
[[nodiscard]] inline std::uint16_t load_le16(const std::uint8_t* in) noexcept {
  return static_cast<std::uint16_t>(in[0] | (static_cast<unsigned>(in[1]) << 8));
}
[[nodiscard]] inline std::uint32_t load_le32(const std::uint8_t* in) noexcept {
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}
[[nodiscard]] inline std::uint64_t load_le64(const std::uint8_t* in) noexcept {
  std::uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}

}  // namespace travd
