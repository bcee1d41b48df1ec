// UDP map output for the motor controller: encoder, sender and decoder.
//
// Purpose: put a robot-centred window of the fused TraversabilityMap on the
// wire in the datagram layout of include/travd/travd_udp.h, and take it off
// the wire again (for tests and tools/travd-udp-recv).
//
// Contract:
// - MapDatagramEncoder and MapReassembler are pure: no sockets, no clock.
// - UdpMapSender owns one non-blocking, connected UDP socket. Its constructor
//   throws InputError naming "host:port" for any start-up problem; publish()
//   never blocks, never throws and never allocates: every send failure is
//   counted by errno class in UdpSenderCounters and the update is dropped.
// - The window is sized once (constructor) and every buffer with it.
// - MapReassembler validates every datagram (length, magic, version, header
//   size, CRC, layout), counts what it rejects, reassembles the chunks of one
//   sequence and hands out a window only when every chunk arrived. It
//   allocates only when the window size changes.
#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fuse/cell_summary.hpp"
#include "fuse/traversability_map.hpp"
#include "travd/travd_udp.h"

namespace travd::udp {

inline constexpr std::size_t kHeaderBytes = TRAVD_UDP_HEADER_BYTES;
inline constexpr std::size_t kCellBytes = TRAVD_UDP_CELL_BYTES;
inline constexpr std::size_t kMaxDatagramBytes = TRAVD_UDP_MAX_DATAGRAM_BYTES;
inline constexpr std::size_t kCellsPerDatagram = TRAVD_UDP_CELLS_PER_DATAGRAM;

// CRC-32/IEEE 802.3 (the one Ethernet, zlib and PNG use). crc32_update()
// continues a running CRC so a datagram can be summed in pieces; start from
// kCrc32Initial and finish with crc32_finish().
inline constexpr std::uint32_t kCrc32Initial = 0xFFFFFFFFu;
[[nodiscard]] std::uint32_t crc32_update(std::uint32_t running, std::span<const std::uint8_t> bytes);
[[nodiscard]] inline std::uint32_t crc32_finish(std::uint32_t running) { return running ^ 0xFFFFFFFFu; }
[[nodiscard]] std::uint32_t crc32_ieee(std::span<const std::uint8_t> bytes);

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
};

// Writes the 64 header bytes exactly as stored (crc32 included).
void write_header(const DatagramHeader& header, std::span<std::uint8_t, kHeaderBytes> out);
[[nodiscard]] DatagramHeader read_header(std::span<const std::uint8_t, kHeaderBytes> in);
// CRC of a whole datagram with its crc32 field taken as zero.
[[nodiscard]] std::uint32_t datagram_crc(std::span<const std::uint8_t> datagram);

// One cell as carried on the wire (travd_udp_cell, host order): the encoder
// sends summarize_cell() of each map cell.
using WireCell = CellSummary;

// Where a robot-centred window sits in the map: window column c, row r is
// map cell (min_ix + c, min_iy + r), with the centre's cell at (width / 2,
// height / 2).
struct WindowPlacement {
  std::int32_t min_ix = 0;
  std::int32_t min_iy = 0;
};
[[nodiscard]] WindowPlacement place_window(double cell_m, const Eigen::Vector2d& centre_m, std::uint16_t width_cells,
                                           std::uint16_t height_cells);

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
  std::vector<std::size_t> datagram_sizes_;
};

struct UdpSenderCounters {
  std::uint64_t updates_offered = 0;    // publish() calls
  std::uint64_t updates_decimated = 0;  // skipped on purpose (decimation)
  std::uint64_t updates_sent = 0;       // every chunk handed to the kernel
  std::uint64_t updates_dropped = 0;    // at least one chunk not sent
  std::uint64_t datagrams_sent = 0;
  // Send failures by errno class.
  std::uint64_t errors_would_block = 0;  // EAGAIN / EWOULDBLOCK: socket buffer full
  std::uint64_t errors_refused = 0;      // ECONNREFUSED: ICMP port unreachable came back
  std::uint64_t errors_no_buffer = 0;    // ENOBUFS / ENOMEM
  std::uint64_t errors_unreachable = 0;  // ENETUNREACH / EHOSTUNREACH / ENETDOWN / EHOSTDOWN
  std::uint64_t errors_other = 0;
  int last_errno = 0;  // of the last failed send, 0 if none
};

struct UdpSenderConfig {
  std::string host;  // numeric IPv4 or IPv6 address (no DNS at start-up)
  std::uint16_t port = 0;
  // Send every decimation-th update, starting with the first.
  std::uint32_t decimation = 1;
  std::uint16_t window_width_cells = 200;
  std::uint16_t window_height_cells = 200;
};

class UdpMapSender {
 public:
  explicit UdpMapSender(const UdpSenderConfig& config);
  UdpMapSender(const std::string& host, std::uint16_t port, std::uint32_t decimation)
      : UdpMapSender(UdpSenderConfig{host, port, decimation}) {}
  ~UdpMapSender();
  UdpMapSender(const UdpMapSender&) = delete;
  UdpMapSender& operator=(const UdpMapSender&) = delete;

  // Returns true when every chunk of this update was sent, false when it was
  // decimated or (partly) dropped; the counters say which.
  bool publish(const TraversabilityMap& map, const Eigen::Vector2d& window_centre_m, std::uint64_t capture_timestamp_ns,
               std::uint32_t degraded_bits, std::uint64_t map_sequence);

  [[nodiscard]] const UdpSenderCounters& counters() const { return counters_; }
  [[nodiscard]] std::size_t datagrams_per_update() const { return encoder_.datagram_count(); }
  // The kernel's send buffer as granted (it may cap what was asked for).
  [[nodiscard]] int send_buffer_bytes() const { return send_buffer_bytes_; }
  [[nodiscard]] const std::string& destination() const { return destination_; }

 private:
  void count_error(int error);

  std::string destination_;  // "host:port", for messages
  std::uint32_t decimation_;
  std::uint64_t publish_calls_ = 0;
  int fd_ = -1;
  int send_buffer_bytes_ = 0;
  MapDatagramEncoder encoder_;
  std::vector<iovec> iovecs_;
  std::vector<mmsghdr> messages_;
  UdpSenderCounters counters_;
};

// Why a datagram was rejected.
enum class DatagramStatus : std::uint8_t {
  kOk,
  kBadLength,      // shorter than a header, or length != header_size + cells
  kBadMagic,
  kBadVersion,
  kBadHeaderSize,  // header_size < 64
  kBadCrc,
  kBadLayout,      // chunk/cell ranges, format or state values impossible
};

// Checks one datagram; on kOk fills header and cells (a view into datagram).
[[nodiscard]] DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, DatagramHeader& header,
                                            std::span<const std::uint8_t>& cells);

// A complete, reassembled window.
struct ReceivedMap {
  std::uint64_t map_sequence = 0;
  std::uint64_t capture_timestamp_ns = 0;
  std::uint32_t stream_id = 0;
  std::uint16_t chunk_count = 0;
  std::uint16_t width_cells = 0;
  std::uint16_t height_cells = 0;
  std::uint16_t cell_size_mm = 0;
  std::int32_t origin_x_mm = 0;
  std::int32_t origin_y_mm = 0;
  std::uint32_t degraded_bits = 0;
  std::vector<WireCell> cells;  // row-major, row 0 = min y

  [[nodiscard]] const WireCell& at(int column, int row) const {
    return cells[static_cast<std::size_t>(row) * width_cells + static_cast<std::size_t>(column)];
  }
  [[nodiscard]] std::array<std::size_t, 4> cells_per_state() const;
};

struct ReassemblyCounters {
  std::uint64_t datagrams = 0;  // everything fed
  std::uint64_t bad_length = 0;
  std::uint64_t bad_magic = 0;
  std::uint64_t bad_version = 0;
  std::uint64_t bad_header_size = 0;
  std::uint64_t crc_failures = 0;
  std::uint64_t bad_layout = 0;   // incl. a chunk disagreeing with its sequence
  std::uint64_t stale = 0;        // sequence older than the newest seen
  std::uint64_t duplicates = 0;   // chunk already received
  std::uint64_t incomplete_dropped = 0;  // sequences abandoned for a newer one
  std::uint64_t stream_restarts = 0;     // stream_id changed (sender restarted)
  std::uint64_t maps_completed = 0;
  [[nodiscard]] std::uint64_t rejected() const {
    return bad_length + bad_magic + bad_version + bad_header_size + crc_failures + bad_layout;
  }
};

class MapReassembler {
 public:
  // Windows larger than max_cells are refused as kBadLayout, so a bogus
  // header cannot make the receiver allocate gigabytes.
  explicit MapReassembler(std::size_t max_cells = 1u << 22);

  enum class Result : std::uint8_t { kRejected, kIgnored, kAccepted, kCompleted };
  // kRejected: invalid (counted by kind); kIgnored: valid but stale or a
  // duplicate; kAccepted: stored; kCompleted: this chunk finished a map,
  // now in last_map().
  Result feed(std::span<const std::uint8_t> datagram);

  [[nodiscard]] const ReceivedMap& last_map() const { return completed_; }
  [[nodiscard]] const ReassemblyCounters& counters() const { return counters_; }

 private:
  void start_sequence(const DatagramHeader& header);
  [[nodiscard]] bool matches_sequence(const DatagramHeader& header) const;

  std::size_t max_cells_;
  bool have_stream_ = false;
  bool assembling_ = false;
  std::uint64_t newest_sequence_ = 0;
  std::uint32_t stream_id_ = 0;
  ReceivedMap partial_;
  ReceivedMap completed_;
  std::vector<std::uint8_t> chunk_seen_;
  std::vector<std::uint32_t> chunk_first_;
  std::vector<std::uint32_t> chunk_cells_;
  std::size_t chunks_received_ = 0;
  ReassemblyCounters counters_;
};

}  // namespace travd::udp
