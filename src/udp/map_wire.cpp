#include "udp/map_wire.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "core/crc32.hpp"
#include "core/little_endian.hpp"

namespace travd::udp {
namespace {

// Rounds half away from zero (as std::lround) and saturates; NaN gives 0.
// Hand-rolled because lround is a libm call.
template <typename Int>
Int saturate(double value) {
  constexpr double kLowest = static_cast<double>(std::numeric_limits<Int>::min());
  constexpr double kHighest = static_cast<double>(std::numeric_limits<Int>::max());
  if (!(value == value)) return 0;
  if (value <= kLowest) return std::numeric_limits<Int>::min();
  if (value >= kHighest) return std::numeric_limits<Int>::max();
  const auto truncated = static_cast<std::int64_t>(value >= 0.0 ? value + 0.5 : value - 0.5);
  return static_cast<Int>(std::clamp<std::int64_t>(truncated, std::numeric_limits<Int>::min(),
                                                   std::numeric_limits<Int>::max()));
}

void write_cell(const WireCell& cell, std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>(cell.state);
  out[1] = cell.p_non_traversable_255;
  store_le16(out + 2, static_cast<std::uint16_t>(cell.height_mm));
}

static_assert(static_cast<int>(CellState::kUnobserved) == TRAVD_UDP_CELL_UNOBSERVED &&
              static_cast<int>(CellState::kUnknown) == TRAVD_UDP_CELL_UNKNOWN &&
              static_cast<int>(CellState::kTraversable) == TRAVD_UDP_CELL_TRAVERSABLE &&
              static_cast<int>(CellState::kNonTraversable) == TRAVD_UDP_CELL_NON_TRAVERSABLE);
static_assert(kProbability255Prior == TRAVD_UDP_PROBABILITY_PRIOR && kHeightMmNone == TRAVD_UDP_HEIGHT_NONE);

}  // namespace

void write_header(const DatagramHeader& header, std::span<std::uint8_t, kHeaderBytes> out) {
  std::uint8_t* p = out.data();
  store_le32(p + 0, header.magic);
  store_le16(p + 4, header.version);
  store_le16(p + 6, header.header_size);
  store_le64(p + 8, header.map_sequence);
  store_le64(p + 16, header.capture_timestamp_ns);
  store_le16(p + 24, header.chunk_index);
  store_le16(p + 26, header.chunk_count);
  store_le16(p + 28, header.window_width_cells);
  store_le16(p + 30, header.window_height_cells);
  store_le16(p + 32, header.cell_size_mm);
  store_le16(p + 34, header.cell_format);
  store_le32(p + 36, static_cast<std::uint32_t>(header.origin_x_mm));
  store_le32(p + 40, static_cast<std::uint32_t>(header.origin_y_mm));
  store_le32(p + 44, header.first_cell_index);
  store_le32(p + 48, header.cell_count);
  store_le32(p + 52, header.degraded_bits);
  store_le32(p + TRAVD_UDP_CRC32_OFFSET, header.crc32);
  store_le32(p + 60, header.stream_id);
  store_le32(p + 64, header.pose_state);
}

DatagramHeader read_header(std::span<const std::uint8_t> in) {
  if (in.size() < kMinHeaderBytes) throw std::invalid_argument("udp: read_header needs 64 bytes");
  const std::uint8_t* p = in.data();
  DatagramHeader header;
  header.magic = load_le32(p + 0);
  header.version = load_le16(p + 4);
  header.header_size = load_le16(p + 6);
  header.map_sequence = load_le64(p + 8);
  header.capture_timestamp_ns = load_le64(p + 16);
  header.chunk_index = load_le16(p + 24);
  header.chunk_count = load_le16(p + 26);
  header.window_width_cells = load_le16(p + 28);
  header.window_height_cells = load_le16(p + 30);
  header.cell_size_mm = load_le16(p + 32);
  header.cell_format = load_le16(p + 34);
  header.origin_x_mm = static_cast<std::int32_t>(load_le32(p + 36));
  header.origin_y_mm = static_cast<std::int32_t>(load_le32(p + 40));
  header.first_cell_index = load_le32(p + 44);
  header.cell_count = load_le32(p + 48);
  header.degraded_bits = load_le32(p + 52);
  header.crc32 = load_le32(p + TRAVD_UDP_CRC32_OFFSET);
  header.stream_id = load_le32(p + 60);
  if (header.header_size >= 68 && in.size() >= 68) header.pose_state = load_le32(p + 64);
  return header;
}

std::uint32_t datagram_crc(std::span<const std::uint8_t> datagram) {
  return crc32_with_zeroed_field(datagram, TRAVD_UDP_CRC32_OFFSET);
}

WireCell read_cell(const std::uint8_t* in) {
  return {static_cast<CellState>(in[0]), in[1], static_cast<std::int16_t>(load_le16(in + 2))};
}

std::size_t chunks_for(std::uint16_t width_cells, std::uint16_t height_cells) {
  const std::size_t cells = static_cast<std::size_t>(width_cells) * height_cells;
  return (cells + kCellsPerDatagram - 1) / kCellsPerDatagram;
}

MapDatagramEncoder::MapDatagramEncoder(std::uint16_t width_cells, std::uint16_t height_cells, std::uint32_t stream_id)
    : width_cells_(width_cells), height_cells_(height_cells), stream_id_(stream_id) {
  if (width_cells == 0 || height_cells == 0) {
    throw std::invalid_argument("udp: the map window needs at least one cell per side");
  }
  const std::size_t chunks = chunks_for(width_cells, height_cells);
  if (chunks > std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument("udp: the map window needs more than 65535 datagrams");
  }
  storage_.assign(chunks * kMaxDatagramBytes, 0);
  const std::size_t cells = static_cast<std::size_t>(width_cells) * height_cells;
  window_.assign(cells, CellSummary{});
  datagram_sizes_.resize(chunks);
  for (std::size_t k = 0; k < chunks; ++k) {
    const std::size_t count = std::min(kCellsPerDatagram, cells - k * kCellsPerDatagram);
    datagram_sizes_[k] = kHeaderBytes + count * kCellBytes;
  }
}

std::span<const std::uint8_t> MapDatagramEncoder::datagram(std::size_t chunk) const {
  return {storage_.data() + chunk * kMaxDatagramBytes, datagram_sizes_.at(chunk)};
}

std::span<std::uint8_t> MapDatagramEncoder::mutable_datagram(std::size_t chunk) {
  return {storage_.data() + chunk * kMaxDatagramBytes, datagram_sizes_.at(chunk)};
}

void MapDatagramEncoder::encode(const TraversabilityMap& map, const Update& update) {
  const double cell_m = map.cell_m();
  const WindowPlacement window = place_window(cell_m, update.window_centre_m, width_cells_, height_cells_);

  DatagramHeader header;
  header.map_sequence = update.map_sequence;
  header.capture_timestamp_ns = update.capture_timestamp_ns;
  header.chunk_count = static_cast<std::uint16_t>(datagram_sizes_.size());
  header.window_width_cells = width_cells_;
  header.window_height_cells = height_cells_;
  header.cell_size_mm = std::max<std::uint16_t>(1, saturate<std::uint16_t>(cell_m * 1000.0));
  header.origin_x_mm = saturate<std::int32_t>(static_cast<double>(window.min_ix) * cell_m * 1000.0);
  header.origin_y_mm = saturate<std::int32_t>(static_cast<double>(window.min_iy) * cell_m * 1000.0);
  header.degraded_bits = update.degraded_bits;
  header.stream_id = stream_id_;
  header.pose_state = update.pose_state;

  summarize_window(map, window.min_ix, window.min_iy, width_cells_, window_);
  for (std::size_t chunk = 0; chunk < datagram_sizes_.size(); ++chunk) {
    std::uint8_t* out = storage_.data() + chunk * kMaxDatagramBytes;
    const std::size_t first = chunk * kCellsPerDatagram;
    const std::size_t count = (datagram_sizes_[chunk] - kHeaderBytes) / kCellBytes;
    header.chunk_index = static_cast<std::uint16_t>(chunk);
    header.first_cell_index = static_cast<std::uint32_t>(first);
    header.cell_count = static_cast<std::uint32_t>(count);
    header.crc32 = 0;
    write_header(header, std::span<std::uint8_t, kHeaderBytes>(out, kHeaderBytes));

    std::uint8_t* cell_out = out + kHeaderBytes;
    for (std::size_t i = 0; i < count; ++i, cell_out += kCellBytes) write_cell(window_[first + i], cell_out);
    store_le32(out + TRAVD_UDP_CRC32_OFFSET, datagram_crc({out, datagram_sizes_[chunk]}));
  }
}

DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, DatagramHeader& header,
                              std::span<const std::uint8_t>& cells) {
  if (datagram.size() < kMinHeaderBytes) return DatagramStatus::kBadLength;
  header = read_header(datagram);
  if (header.magic != TRAVD_UDP_MAGIC) return DatagramStatus::kBadMagic;
  if (header.version != TRAVD_UDP_VERSION) return DatagramStatus::kBadVersion;
  if (header.header_size < kMinHeaderBytes) return DatagramStatus::kBadHeaderSize;
  if (datagram.size() < header.header_size ||
      datagram.size() - header.header_size != static_cast<std::uint64_t>(header.cell_count) * kCellBytes) {
    return DatagramStatus::kBadLength;
  }
  if (header.crc32 != datagram_crc(datagram)) return DatagramStatus::kBadCrc;
  const std::uint64_t window_cells = static_cast<std::uint64_t>(header.window_width_cells) * header.window_height_cells;
  if (header.cell_format != TRAVD_UDP_CELL_FORMAT_STATE_P_HEIGHT || header.chunk_count == 0 ||
      header.chunk_index >= header.chunk_count || window_cells == 0 || header.cell_size_mm == 0 ||
      header.cell_count == 0 || static_cast<std::uint64_t>(header.first_cell_index) + header.cell_count > window_cells) {
    return DatagramStatus::kBadLayout;
  }
  cells = datagram.subspan(header.header_size);
  for (std::size_t i = 0; i < cells.size(); i += kCellBytes) {
    if (cells[i] > TRAVD_UDP_CELL_NON_TRAVERSABLE) return DatagramStatus::kBadLayout;
  }
  return DatagramStatus::kOk;
}

}  // namespace travd::udp
