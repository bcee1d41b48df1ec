#include "udp/map_reassembler.hpp"

#include <utility>

namespace travd::udp {

std::array<std::size_t, 4> ReceivedMap::cells_per_state() const {
  std::array<std::size_t, 4> counts{};
  for (const WireCell& cell : cells) ++counts[static_cast<std::size_t>(cell.state) & 3u];
  return counts;
}

MapReassembler::MapReassembler(std::size_t max_cells) : max_cells_(max_cells) {}

void MapReassembler::start_sequence(const DatagramHeader& header) {
  partial_.map_sequence = header.map_sequence;
  partial_.capture_timestamp_ns = header.capture_timestamp_ns;
  partial_.stream_id = header.stream_id;
  partial_.chunk_count = header.chunk_count;
  partial_.width_cells = header.window_width_cells;
  partial_.height_cells = header.window_height_cells;
  partial_.cell_size_mm = header.cell_size_mm;
  partial_.origin_x_mm = header.origin_x_mm;
  partial_.origin_y_mm = header.origin_y_mm;
  partial_.degraded_bits = header.degraded_bits;
  partial_.pose_state = header.pose_state;
  // resize() keeps the capacity, so a steady window size never reallocates.
  partial_.cells.resize(static_cast<std::size_t>(header.window_width_cells) * header.window_height_cells);
  chunk_seen_.assign(header.chunk_count, 0);
  chunk_first_.resize(header.chunk_count);
  chunk_cells_.resize(header.chunk_count);
  chunks_received_ = 0;
  assembling_ = true;
  newest_sequence_ = header.map_sequence;
}

bool MapReassembler::matches_sequence(const DatagramHeader& header) const {
  return header.chunk_count == partial_.chunk_count && header.window_width_cells == partial_.width_cells &&
         header.window_height_cells == partial_.height_cells && header.cell_size_mm == partial_.cell_size_mm &&
         header.origin_x_mm == partial_.origin_x_mm && header.origin_y_mm == partial_.origin_y_mm &&
         header.capture_timestamp_ns == partial_.capture_timestamp_ns && header.degraded_bits == partial_.degraded_bits && header.pose_state == partial_.pose_state;
}

MapReassembler::Result MapReassembler::feed(std::span<const std::uint8_t> datagram) {
  ++counters_.datagrams;
  DatagramHeader header;
  std::span<const std::uint8_t> cells;
  switch (parse_datagram(datagram, header, cells)) {
    case DatagramStatus::kOk:
      break;
    case DatagramStatus::kBadLength:
      ++counters_.bad_length;
      return Result::kRejected;
    case DatagramStatus::kBadMagic:
      ++counters_.bad_magic;
      return Result::kRejected;
    case DatagramStatus::kBadVersion:
      ++counters_.bad_version;
      return Result::kRejected;
    case DatagramStatus::kBadHeaderSize:
      ++counters_.bad_header_size;
      return Result::kRejected;
    case DatagramStatus::kBadCrc:
      ++counters_.crc_failures;
      return Result::kRejected;
    case DatagramStatus::kBadLayout:
      ++counters_.bad_layout;
      return Result::kRejected;
  }
  const std::size_t window_cells = static_cast<std::size_t>(header.window_width_cells) * header.window_height_cells;
  if (window_cells > max_cells_) {
    ++counters_.bad_layout;
    return Result::kRejected;
  }

  const bool new_stream = !have_stream_ || header.stream_id != stream_id_;
  if (new_stream || header.map_sequence > newest_sequence_) {
    if (assembling_) ++counters_.incomplete_dropped;
    if (new_stream && have_stream_) ++counters_.stream_restarts;
    have_stream_ = true;
    stream_id_ = header.stream_id;
    start_sequence(header);
  } else if (header.map_sequence < newest_sequence_) {
    ++counters_.stale;
    return Result::kIgnored;
  } else if (!assembling_) {
    ++counters_.duplicates;  // a chunk of the map already completed (or abandoned)
    return Result::kIgnored;
  } else if (!matches_sequence(header)) {
    ++counters_.bad_layout;
    return Result::kRejected;
  }

  if (chunk_seen_[header.chunk_index] != 0) {
    ++counters_.duplicates;
    return Result::kIgnored;
  }
  chunk_seen_[header.chunk_index] = 1;
  chunk_first_[header.chunk_index] = header.first_cell_index;
  chunk_cells_[header.chunk_index] = header.cell_count;
  ++chunks_received_;
  WireCell* out = partial_.cells.data() + header.first_cell_index;
  for (std::size_t i = 0; i < cells.size(); i += kCellBytes, ++out) *out = read_cell(&cells[i]);
  if (chunks_received_ < partial_.chunk_count) return Result::kAccepted;

  // All chunks are in; they must tile the window exactly, in order.
  assembling_ = false;
  std::uint64_t expected_first = 0;
  for (std::size_t k = 0; k < chunk_first_.size(); ++k) {
    if (chunk_first_[k] != expected_first) {
      ++counters_.bad_layout;
      return Result::kRejected;
    }
    expected_first += chunk_cells_[k];
  }
  if (expected_first != window_cells) {
    ++counters_.bad_layout;
    return Result::kRejected;
  }
  std::swap(partial_, completed_);
  ++counters_.maps_completed;
  return Result::kCompleted;
}

}  // namespace travd::udp
