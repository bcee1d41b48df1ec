// UDP map output, the receiver side: reassembles the datagrams of one map
// update into a complete window.
//
// Purpose: what a motor controller does with travd's datagrams, in C++, for
// tests (the daemon's UDP maps must equal its shm maps cell for cell) and
// tools/travd-udp-recv.
//
// Contract:
// - Pure: no sockets, no clock; the caller feeds datagrams as they arrive.
// - Every datagram is validated by parse_datagram() (udp/map_wire.hpp:
//   length, magic, version, header size, CRC, layout) and what is rejected is
//   counted by kind. Windows larger than max_cells are refused as bad layout.
// - Chunks of the newest sequence are collected; a newer sequence abandons an
//   incomplete one (counted), older ones are ignored as stale, a repeated
//   chunk as a duplicate, a changed stream_id restarts the stream. A window is
//   handed out (last_map()) only when every chunk arrived and the chunks tile
//   it exactly, in order.
// - Allocates only when the window size changes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "udp/map_wire.hpp"

namespace travd::udp {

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
  std::uint32_t pose_state = 0;  // travd_pose_state.h; 0 = not reported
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
