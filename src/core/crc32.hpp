// CRC-32/IEEE 802.3, the checksum of travd's wire formats.
//
// Purpose: the UDP map datagrams (include/travd/travd_udp.h) and the odometry
// datagrams (include/travd/travd_odom.h) both carry this CRC; one
// implementation here keeps them bit-identical and lets each transport depend
// on core rather than on the other.
//
// Contract: the variant those headers document (the one Ethernet, zlib and PNG
// use): reflected polynomial 0xEDB88320, initial value 0xFFFFFFFF, final XOR
// 0xFFFFFFFF; crc32_ieee("123456789") == 0xCBF43926. Pure, no allocation,
// no I/O; the tables are built at compile time.
// - crc32_update() continues a running CRC so a buffer can be summed in
//   pieces: start from kCrc32Initial, finish with crc32_finish().
// - crc32_with_zeroed_field() is the CRC of a datagram whose own crc32 field
//   (4 bytes at field_offset) counts as zero; bytes.size() >= field_offset + 4.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace travd {

inline constexpr std::uint32_t kCrc32Initial = 0xFFFFFFFFu;

[[nodiscard]] std::uint32_t crc32_update(std::uint32_t running, std::span<const std::uint8_t> bytes) noexcept;
[[nodiscard]] inline std::uint32_t crc32_finish(std::uint32_t running) noexcept { return running ^ 0xFFFFFFFFu; }
[[nodiscard]] std::uint32_t crc32_ieee(std::span<const std::uint8_t> bytes) noexcept;
[[nodiscard]] std::uint32_t crc32_with_zeroed_field(std::span<const std::uint8_t> bytes,
                                                    std::size_t field_offset) noexcept;

}  // namespace travd
