// UDP map output, the wire format: datagram headers, the encoder that turns
// a map window into datagrams, and the check of one received datagram.
//
// Purpose: the byte layout of include/travd/travd_udp.h in C++, in one place,
// for the sender (udp/map_sender.hpp), the reassembler
// (udp/map_reassembler.hpp), tests and tools/travd-udp-recv.
//
// Contract:
// - Pure: no sockets, no clock. Every multi-byte field is written and read
//   little-endian whatever the host; the CRC is core's CRC-32/IEEE over the
//   whole datagram with its crc32 field taken as zero.
// - The encoder places its window with place_window() (fuse/map_window.hpp,
//   the placement the shm output and the snapshot use too) and sends
//   summarize_cell() of each map cell (fuse/cell_summary.hpp). Its buffers are
//   sized by the constructor; encode() never allocates.
// - parse_datagram() validates length, magic, version, header size, CRC and
//   layout, in that order, and names the first failure.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fuse/cell_summary.hpp"
#include "fuse/map_window.hpp"
#include "fuse/traversability_map.hpp"
#include "travd/travd_udp.h"

namespace travd::udp {

inline constexpr std::size_t kHeaderBytes = TRAVD_UDP_HEADER_BYTES;        // what the encoder writes
inline constexpr std::size_t kMinHeaderBytes = TRAVD_UDP_MIN_HEADER_BYTES;  // what a datagram must have
inline constexpr std::size_t kCellBytes = TRAVD_UDP_CELL_BYTES;
inline constexpr std::size_t kMaxDatagramBytes = TRAVD_UDP_MAX_DATAGRAM_BYTES;
inline constexpr std::size_t kCellsPerDatagram = TRAVD_UDP_CELLS_PER_DATAGRAM;

// Host-order copy of travd_udp_header (the wire is always little-endian).
struct DatagramHeader {
  std::uint32_t magic = TRAVD_UDP_MAGIC;
  std::uint16_t version = TRAVD_UDP_VERSION;
  std::uint16_t header_size = TRAVD_UDP_HEADER_BYTES;
  std::uint64_t map_sequence = 0;
  std::uint64_t capture_timestamp_ns = 0;
  std::uint16_t chunk_index = 0;
  std::uint16_t chunk_count = 0;
  std::uint16_t window_width_cells = 0;
  std::uint16_t window_height_cells = 0;
  std::uint16_t cell_size_mm = 0;
  std::uint16_t cell_format = TRAVD_UDP_CELL_FORMAT_STATE_P_HEIGHT;
  std::int32_t origin_x_mm = 0;
  std::int32_t origin_y_mm = 0;
  std::uint32_t first_cell_index = 0;
  std::uint32_t cell_count = 0;
  std::uint32_t degraded_bits = 0;
  std::uint32_t crc32 = 0;
  std::uint32_t stream_id = 0;
  std::uint32_t pose_state = 0;  // 0 when the datagram's header_size ends before it
};

// Writes the kHeaderBytes header bytes exactly as stored (crc32 included).
void write_header(const DatagramHeader& header, std::span<std::uint8_t, kHeaderBytes> out);
// Reads a header from the first bytes of in (at least kMinHeaderBytes): the
// fields past the first 64 bytes only where in and header_size cover them.
[[nodiscard]] DatagramHeader read_header(std::span<const std::uint8_t> in);
// CRC of a whole datagram with its crc32 field taken as zero.
[[nodiscard]] std::uint32_t datagram_crc(std::span<const std::uint8_t> datagram);

// One cell as carried on the wire (travd_udp_cell, host order): the encoder
// sends summarize_cell() of each map cell.
using WireCell = CellSummary;

// Number of datagrams a width x height window takes.
[[nodiscard]] std::size_t chunks_for(std::uint16_t width_cells, std::uint16_t height_cells);

// Turns a map window into its datagrams, in buffers sized by the constructor.
class MapDatagramEncoder {
 public:
  // width/height >= 1; throws std::invalid_argument otherwise.
  MapDatagramEncoder(std::uint16_t width_cells, std::uint16_t height_cells, std::uint32_t stream_id);

  struct Update {
    Eigen::Vector2d window_centre_m = Eigen::Vector2d::Zero();
    std::uint64_t capture_timestamp_ns = 0;
    std::uint32_t degraded_bits = 0;
    std::uint64_t map_sequence = 0;
    std::uint32_t pose_state = 0;
  };
  // Fills datagram(0 .. datagram_count()-1). Never allocates.
  void encode(const TraversabilityMap& map, const Update& update);

  [[nodiscard]] std::size_t datagram_count() const { return datagram_sizes_.size(); }
  [[nodiscard]] std::span<const std::uint8_t> datagram(std::size_t chunk) const;
  // Mutable access exists so tests can corrupt bytes on purpose.
  [[nodiscard]] std::span<std::uint8_t> mutable_datagram(std::size_t chunk);
  [[nodiscard]] std::uint16_t width_cells() const { return width_cells_; }
  [[nodiscard]] std::uint16_t height_cells() const { return height_cells_; }
  [[nodiscard]] std::uint32_t stream_id() const { return stream_id_; }

 private:
  std::uint16_t width_cells_;
  std::uint16_t height_cells_;
  std::uint32_t stream_id_;
  std::vector<std::uint8_t> storage_;  // datagram k at k * kMaxDatagramBytes
  std::vector<CellSummary> window_;    // the window's cells, row-major, sized once
  std::vector<std::size_t> datagram_sizes_;
};

// Why a datagram was rejected.
enum class DatagramStatus : std::uint8_t {
  kOk,
  kBadLength,      // shorter than a header, or length != header_size + cells
  kBadMagic,
  kBadVersion,
  kBadHeaderSize,  // header_size < kMinHeaderBytes (64)
  kBadCrc,
  kBadLayout,      // chunk/cell ranges, format or state values impossible
};

// Checks one datagram; on kOk fills header and cells (a view into datagram).
[[nodiscard]] DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, DatagramHeader& header,
                                            std::span<const std::uint8_t>& cells);

// Reads the cell at `in` (kCellBytes bytes) of a datagram parse_datagram() accepted.
[[nodiscard]] WireCell read_cell(const std::uint8_t* in);

}  // namespace travd::udp
