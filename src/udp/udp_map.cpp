#include "udp/udp_map.hpp"

#include <netdb.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>

#include "core/error.hpp"

namespace travd::udp {
namespace {

constexpr std::uint32_t kCrc32ReflectedPolynomial = 0xEDB88320u;

// Slicing-by-8: table[k][b] is the CRC contribution of byte b followed by k
// zero bytes, so eight input bytes cost eight independent look-ups instead of
// a chain of eight dependent ones (a 200x200 window is 160 kB per update).
using Crc32Tables = std::array<std::array<std::uint32_t, 256>, 8>;
constexpr Crc32Tables make_crc32_tables() {
  Crc32Tables tables{};
  for (std::uint32_t byte = 0; byte < 256; ++byte) {
    std::uint32_t value = byte;
    for (int bit = 0; bit < 8; ++bit) {
      value = (value & 1u) != 0 ? (value >> 1) ^ kCrc32ReflectedPolynomial : value >> 1;
    }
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
constexpr Crc32Tables kCrc32Tables = make_crc32_tables();

// Explicit byte order, so the wire format does not depend on the host's.
void store_u16(std::uint8_t* out, std::uint16_t value) {
  out[0] = static_cast<std::uint8_t>(value);
  out[1] = static_cast<std::uint8_t>(value >> 8);
}
void store_u32(std::uint8_t* out, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
void store_u64(std::uint8_t* out, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
std::uint16_t load_u16(const std::uint8_t* in) {
  return static_cast<std::uint16_t>(in[0] | (static_cast<unsigned>(in[1]) << 8));
}
std::uint32_t load_u32(const std::uint8_t* in) {
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}
std::uint64_t load_u64(const std::uint8_t* in) {
  std::uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}

// Rounds half away from zero (as std::lround) and saturates; NaN gives 0.
// Hand-rolled because lround is a libm call and this runs for every cell.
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

std::uint32_t random_stream_id() {
  try {
    std::random_device device;
    return static_cast<std::uint32_t>(device());
  } catch (const std::exception&) {
    // No entropy source: still distinguishes restarts that get a new pid.
    return static_cast<std::uint32_t>(::getpid()) * 2654435761u;
  }
}

std::string describe_destination(const std::string& host, std::uint16_t port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

// Runs before any member is built, so a bad window is reported with the
// address rather than as the encoder's std::invalid_argument.
const UdpSenderConfig& checked(const UdpSenderConfig& config) {
  auto fail = [&config](const std::string& message) {
    throw InputError(describe_destination(config.host, config.port), message);
  };
  if (config.decimation == 0) fail("udp decimation must be at least 1");
  if (config.port == 0) fail("udp port must be 1..65535");
  if (config.window_width_cells == 0 || config.window_height_cells == 0) fail("udp map window must not be empty");
  if (chunks_for(config.window_width_cells, config.window_height_cells) > std::numeric_limits<std::uint16_t>::max()) {
    fail("udp map window needs more than 65535 datagrams");
  }
  return config;
}

}  // namespace

std::uint32_t crc32_update(std::uint32_t running, std::span<const std::uint8_t> bytes) {
  const auto& t = kCrc32Tables;
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  for (; left >= 8; left -= 8, p += 8) {
    const std::uint32_t low = running ^ load_u32(p);
    const std::uint32_t high = load_u32(p + 4);
    running = t[7][low & 0xFFu] ^ t[6][(low >> 8) & 0xFFu] ^ t[5][(low >> 16) & 0xFFu] ^ t[4][low >> 24] ^
              t[3][high & 0xFFu] ^ t[2][(high >> 8) & 0xFFu] ^ t[1][(high >> 16) & 0xFFu] ^ t[0][high >> 24];
  }
  for (; left > 0; --left, ++p) running = t[0][(running ^ *p) & 0xFFu] ^ (running >> 8);
  return running;
}

std::uint32_t crc32_ieee(std::span<const std::uint8_t> bytes) {
  return crc32_finish(crc32_update(kCrc32Initial, bytes));
}

void write_header(const DatagramHeader& header, std::span<std::uint8_t, kHeaderBytes> out) {
  std::uint8_t* p = out.data();
  store_u32(p + 0, header.magic);
  store_u16(p + 4, header.version);
  store_u16(p + 6, header.header_size);
  store_u64(p + 8, header.map_sequence);
  store_u64(p + 16, header.capture_timestamp_ns);
  store_u16(p + 24, header.chunk_index);
  store_u16(p + 26, header.chunk_count);
  store_u16(p + 28, header.window_width_cells);
  store_u16(p + 30, header.window_height_cells);
  store_u16(p + 32, header.cell_size_mm);
  store_u16(p + 34, header.cell_format);
  store_u32(p + 36, static_cast<std::uint32_t>(header.origin_x_mm));
  store_u32(p + 40, static_cast<std::uint32_t>(header.origin_y_mm));
  store_u32(p + 44, header.first_cell_index);
  store_u32(p + 48, header.cell_count);
  store_u32(p + 52, header.degraded_bits);
  store_u32(p + TRAVD_UDP_CRC32_OFFSET, header.crc32);
  store_u32(p + 60, header.stream_id);
}

DatagramHeader read_header(std::span<const std::uint8_t, kHeaderBytes> in) {
  const std::uint8_t* p = in.data();
  DatagramHeader header;
  header.magic = load_u32(p + 0);
  header.version = load_u16(p + 4);
  header.header_size = load_u16(p + 6);
  header.map_sequence = load_u64(p + 8);
  header.capture_timestamp_ns = load_u64(p + 16);
  header.chunk_index = load_u16(p + 24);
  header.chunk_count = load_u16(p + 26);
  header.window_width_cells = load_u16(p + 28);
  header.window_height_cells = load_u16(p + 30);
  header.cell_size_mm = load_u16(p + 32);
  header.cell_format = load_u16(p + 34);
  header.origin_x_mm = static_cast<std::int32_t>(load_u32(p + 36));
  header.origin_y_mm = static_cast<std::int32_t>(load_u32(p + 40));
  header.first_cell_index = load_u32(p + 44);
  header.cell_count = load_u32(p + 48);
  header.degraded_bits = load_u32(p + 52);
  header.crc32 = load_u32(p + TRAVD_UDP_CRC32_OFFSET);
  header.stream_id = load_u32(p + 60);
  return header;
}

std::uint32_t datagram_crc(std::span<const std::uint8_t> datagram) {
  static constexpr std::array<std::uint8_t, 4> kZeroCrc{};
  std::uint32_t running = crc32_update(kCrc32Initial, datagram.first(TRAVD_UDP_CRC32_OFFSET));
  running = crc32_update(running, kZeroCrc);
  running = crc32_update(running, datagram.subspan(TRAVD_UDP_CRC32_OFFSET + kZeroCrc.size()));
  return crc32_finish(running);
}

static_assert(static_cast<int>(CellState::kUnobserved) == TRAVD_UDP_CELL_UNOBSERVED &&
              static_cast<int>(CellState::kUnknown) == TRAVD_UDP_CELL_UNKNOWN &&
              static_cast<int>(CellState::kTraversable) == TRAVD_UDP_CELL_TRAVERSABLE &&
              static_cast<int>(CellState::kNonTraversable) == TRAVD_UDP_CELL_NON_TRAVERSABLE);
static_assert(kProbability255Prior == TRAVD_UDP_PROBABILITY_PRIOR && kHeightMmNone == TRAVD_UDP_HEIGHT_NONE);

WindowPlacement place_window(double cell_m, const Eigen::Vector2d& centre_m, std::uint16_t width_cells,
                             std::uint16_t height_cells) {
  const auto centre_ix = saturate<std::int32_t>(std::floor(centre_m.x() / cell_m));
  const auto centre_iy = saturate<std::int32_t>(std::floor(centre_m.y() / cell_m));
  // int64 so a centre near the int32 limit cannot overflow.
  const auto min_ix = static_cast<std::int64_t>(centre_ix) - width_cells / 2;
  const auto min_iy = static_cast<std::int64_t>(centre_iy) - height_cells / 2;
  constexpr auto kLowest = static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::min());
  return {static_cast<std::int32_t>(std::max(min_ix, kLowest)), static_cast<std::int32_t>(std::max(min_iy, kLowest))};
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

  CellSummarizer summarize;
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
    auto column = static_cast<std::int32_t>(first % width_cells_);
    auto row = static_cast<std::int32_t>(first / width_cells_);
    for (std::size_t i = 0; i < count; ++i, cell_out += kCellBytes) {
      const WireCell wire = summarize(map, map.find(window.min_ix + column, window.min_iy + row));
      cell_out[0] = static_cast<std::uint8_t>(wire.state);
      cell_out[1] = wire.p_non_traversable_255;
      store_u16(cell_out + 2, static_cast<std::uint16_t>(wire.height_mm));
      if (++column == width_cells_) {
        column = 0;
        ++row;
      }
    }
    store_u32(out + TRAVD_UDP_CRC32_OFFSET, datagram_crc({out, datagram_sizes_[chunk]}));
  }
}

UdpMapSender::UdpMapSender(const UdpSenderConfig& config)
    : destination_(describe_destination(checked(config).host, config.port)),
      decimation_(config.decimation),
      encoder_(config.window_width_cells, config.window_height_cells, random_stream_id()) {
  auto fail = [this](const std::string& message) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw InputError(destination_, message);
  };
  // Numeric only: a hostname would need DNS, which can block start-up for
  // seconds on a robot whose network is not up yet.
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* resolved = nullptr;
  const std::string port_text = std::to_string(config.port);
  const int gai = ::getaddrinfo(config.host.c_str(), port_text.c_str(), &hints, &resolved);
  if (gai != 0 || resolved == nullptr) {
    fail(std::string("not a numeric IPv4/IPv6 address: ") + ::gai_strerror(gai));
  }
  fd_ = ::socket(resolved->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    const int error = errno;
    ::freeaddrinfo(resolved);
    fail(std::string("cannot create UDP socket: ") + std::strerror(error));
  }
  // One update is sent as a burst; ask for room for all of it so a healthy
  // link does not see EAGAIN. The kernel may grant less (net.core.wmem_max).
  const int wanted = static_cast<int>(std::min<std::size_t>(encoder_.datagram_count() * 4096, 1u << 24));
  if (wanted > 0) (void)::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &wanted, sizeof(wanted));
  socklen_t granted_size = sizeof(send_buffer_bytes_);
  (void)::getsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &send_buffer_bytes_, &granted_size);

  const int connected = ::connect(fd_, resolved->ai_addr, resolved->ai_addrlen);
  const int connect_error = errno;
  ::freeaddrinfo(resolved);
  if (connected != 0) fail(std::string("cannot connect UDP socket: ") + std::strerror(connect_error));

  iovecs_.resize(encoder_.datagram_count());
  messages_.resize(encoder_.datagram_count());
  for (std::size_t k = 0; k < messages_.size(); ++k) {
    const auto bytes = encoder_.datagram(k);
    iovecs_[k].iov_base = const_cast<std::uint8_t*>(bytes.data());
    iovecs_[k].iov_len = bytes.size();
    messages_[k] = mmsghdr{};
    messages_[k].msg_hdr.msg_iov = &iovecs_[k];
    messages_[k].msg_hdr.msg_iovlen = 1;
  }
}

UdpMapSender::~UdpMapSender() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpMapSender::count_error(int error) {
  counters_.last_errno = error;
  switch (error) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
      ++counters_.errors_would_block;
      break;
    case ECONNREFUSED:
      ++counters_.errors_refused;
      break;
    case ENOBUFS:
    case ENOMEM:
      ++counters_.errors_no_buffer;
      break;
    case ENETUNREACH:
    case EHOSTUNREACH:
    case ENETDOWN:
    case EHOSTDOWN:
      ++counters_.errors_unreachable;
      break;
    default:
      ++counters_.errors_other;
      break;
  }
}

bool UdpMapSender::publish(const TraversabilityMap& map, const Eigen::Vector2d& window_centre_m,
                           std::uint64_t capture_timestamp_ns, std::uint32_t degraded_bits, std::uint64_t map_sequence) {
  ++counters_.updates_offered;
  const bool due = publish_calls_ % decimation_ == 0;
  ++publish_calls_;
  if (!due) {
    ++counters_.updates_decimated;
    return false;
  }
  encoder_.encode(map, {window_centre_m, capture_timestamp_ns, degraded_bits, map_sequence});

  // A pending ECONNREFUSED (or EINTR) belongs to an earlier datagram and the
  // message it failed was not sent, so it is worth retrying - a bounded
  // number of times, because on a dead port every datagram refuses again.
  constexpr int kMaxRetries = 2;
  int retries = 0;
  std::size_t next = 0;
  const std::size_t total = messages_.size();
  while (next < total) {
    const auto batch = static_cast<unsigned>(std::min<std::size_t>(total - next, 1024));
    const int sent = ::sendmmsg(fd_, &messages_[next], batch, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (sent > 0) {
      next += static_cast<std::size_t>(sent);
      counters_.datagrams_sent += static_cast<std::uint64_t>(sent);
      continue;
    }
    const int error = sent == 0 ? EAGAIN : errno;
    count_error(error);
    if ((error == ECONNREFUSED || error == EINTR) && retries < kMaxRetries) {
      ++retries;
      continue;
    }
    break;
  }
  if (next == total) {
    ++counters_.updates_sent;
    return true;
  }
  ++counters_.updates_dropped;
  return false;
}

DatagramStatus parse_datagram(std::span<const std::uint8_t> datagram, DatagramHeader& header,
                              std::span<const std::uint8_t>& cells) {
  if (datagram.size() < kHeaderBytes) return DatagramStatus::kBadLength;
  header = read_header(datagram.first<kHeaderBytes>());
  if (header.magic != TRAVD_UDP_MAGIC) return DatagramStatus::kBadMagic;
  if (header.version != TRAVD_UDP_VERSION) return DatagramStatus::kBadVersion;
  if (header.header_size < kHeaderBytes) return DatagramStatus::kBadHeaderSize;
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
         header.capture_timestamp_ns == partial_.capture_timestamp_ns && header.degraded_bits == partial_.degraded_bits;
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
  for (std::size_t i = 0; i < cells.size(); i += kCellBytes, ++out) {
    out->state = static_cast<CellState>(cells[i]);
    out->p_non_traversable_255 = cells[i + 1];
    out->height_mm = static_cast<std::int16_t>(load_u16(&cells[i + 2]));
  }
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
