#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#include "core/crc32.hpp"
#include "core/error.hpp"
#include "core/little_endian.hpp"
#include "support/counting_allocator.hpp"
#include "udp/map_reassembler.hpp"
#include "udp/map_sender.hpp"
#include "udp/map_wire.hpp"

using travd::CellState;
using travd::FuseConfig;
using travd::Traversability;
using travd::TraversabilityMap;
using travd::udp::MapDatagramEncoder;
using travd::udp::MapReassembler;
using travd::udp::WireCell;

namespace {

constexpr double kCellM = 0.04;
// The test map covers these cells; everything else is unobserved.
constexpr std::int32_t kMinIx = -30, kMaxIx = 89, kMinIy = -40, kMaxIy = 59;

int category(std::int32_t ix, std::int32_t iy) { return ((ix * 3 + iy * 5) % 4 + 4) % 4; }
float height_m(std::int32_t ix, std::int32_t iy) { return 0.01f * static_cast<float>((ix - 2 * iy) % 50) - 0.2f; }

// Category 0: never observed; 1: one traversable observation at 2 m
// (p = 1/3); 2: one non-traversable observation at 2 m (p = 2/3); 3: one
// non-traversable observation at 4 m, too weak to leave the unknown band
// (p = 0.5 + 1/18). 255 * p is never near a rounding tie.
TraversabilityMap make_map() {
  TraversabilityMap map(FuseConfig{}, kCellM);
  for (std::int32_t iy = kMinIy; iy <= kMaxIy; ++iy) {
    for (std::int32_t ix = kMinIx; ix <= kMaxIx; ++ix) {
      switch (category(ix, iy)) {
        case 1: map.update(ix, iy, Traversability::kTraversable, 2.0, height_m(ix, iy)); break;
        case 2: map.update(ix, iy, Traversability::kNonTraversable, 2.0, height_m(ix, iy)); break;
        case 3: map.update(ix, iy, Traversability::kNonTraversable, 4.0, height_m(ix, iy)); break;
        default: break;
      }
    }
  }
  return map;
}

// What the wire must carry for map cell (ix, iy), from the pattern and
// Eq. 13 rather than from the map.
WireCell expected_cell(std::int32_t ix, std::int32_t iy) {
  const bool inside = ix >= kMinIx && ix <= kMaxIx && iy >= kMinIy && iy <= kMaxIy;
  const int kind = inside ? category(ix, iy) : 0;
  if (kind == 0) return {CellState::kUnobserved, 128, INT16_MIN};
  const double p = kind == 1 ? 1.0 / 3.0 : kind == 2 ? 2.0 / 3.0 : 0.5 + 1.0 / 18.0;
  const CellState state = kind == 1 ? CellState::kTraversable : kind == 2 ? CellState::kNonTraversable : CellState::kUnknown;
  return {state, static_cast<std::uint8_t>(std::lround(255.0 * p)),
          static_cast<std::int16_t>(std::lround(1000.0 * static_cast<double>(height_m(ix, iy))))};
}

// Compares a received window with the expectation; returns mismatching cells.
std::size_t count_mismatches(const travd::udp::ReceivedMap& received, std::int32_t min_ix, std::int32_t min_iy) {
  std::size_t mismatches = 0;
  for (int row = 0; row < received.height_cells; ++row) {
    for (int column = 0; column < received.width_cells; ++column) {
      if (!(received.at(column, row) == expected_cell(min_ix + column, min_iy + row))) ++mismatches;
    }
  }
  return mismatches;
}

struct LoopbackReceiver {
  int fd = -1;
  std::uint16_t port = 0;
  LoopbackReceiver() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    const int wanted = 1 << 20;
    (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &wanted, sizeof(wanted));
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = 0;  // ephemeral
    REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0);
    socklen_t size = sizeof(address);
    REQUIRE(::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) == 0);
    port = ntohs(address.sin_port);
  }
  ~LoopbackReceiver() { ::close(fd); }
  LoopbackReceiver(const LoopbackReceiver&) = delete;
  LoopbackReceiver& operator=(const LoopbackReceiver&) = delete;

  // Feeds everything that arrives until `quiet_ms` pass without a datagram.
  std::size_t drain(MapReassembler& reassembler, std::vector<std::uint64_t>* completed_sequences = nullptr,
                    int quiet_ms = 200) const {
    std::vector<std::uint8_t> buffer(65536);
    std::size_t datagrams = 0;
    for (;;) {
      pollfd waiting{fd, POLLIN, 0};
      if (::poll(&waiting, 1, quiet_ms) <= 0) return datagrams;
      const ssize_t received = ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
      if (received < 0) continue;
      ++datagrams;
      if (reassembler.feed({buffer.data(), static_cast<std::size_t>(received)}) == MapReassembler::Result::kCompleted &&
          completed_sequences != nullptr) {
        completed_sequences->push_back(reassembler.last_map().map_sequence);
      }
    }
  }
};

}  // namespace

TEST_CASE("header bytes follow the layout of travd_udp.h, little-endian", "[udp]") {
  travd::udp::DatagramHeader header;
  header.map_sequence = 0x0102030405060708ull;
  header.capture_timestamp_ns = 0x1112131415161718ull;
  header.chunk_index = 0x2122;
  header.chunk_count = 0x2324;
  header.window_width_cells = 0x2526;
  header.window_height_cells = 0x2728;
  header.cell_size_mm = 40;
  header.origin_x_mm = -800;
  header.origin_y_mm = 0x31323334;
  header.first_cell_index = 0x41424344;
  header.cell_count = 0x45464748;
  header.degraded_bits = 0x51525354;
  header.crc32 = 0x61626364;
  header.stream_id = 0x71727374;
  header.pose_state = 0x81828384;
  std::array<std::uint8_t, travd::udp::kHeaderBytes> bytes{};
  travd::udp::write_header(header, bytes);

  CHECK(bytes[0] == 'T');
  CHECK(bytes[1] == 'V');
  CHECK(bytes[2] == 'D');
  CHECK(bytes[3] == 'U');
  CHECK(bytes[4] == 1);   // version, low byte first
  CHECK(bytes[6] == 72);  // header size
  CHECK(bytes[8] == 0x08);
  CHECK(bytes[15] == 0x01);
  CHECK(bytes[16] == 0x18);
  CHECK(bytes[24] == 0x22);
  CHECK(bytes[27] == 0x23);
  CHECK(bytes[28] == 0x26);
  CHECK(bytes[31] == 0x27);
  CHECK(bytes[32] == 40);
  CHECK(bytes[34] == TRAVD_UDP_CELL_FORMAT_STATE_P_HEIGHT);
  CHECK(bytes[36] == 0xE0);  // -800 = 0xFFFFFCE0
  CHECK(bytes[39] == 0xFF);
  CHECK(bytes[40] == 0x34);
  CHECK(bytes[44] == 0x44);
  CHECK(bytes[48] == 0x48);
  CHECK(bytes[52] == 0x54);
  CHECK(bytes[56] == 0x64);
  CHECK(bytes[63] == 0x71);
  CHECK(bytes[64] == 0x84);
  CHECK(bytes[67] == 0x81);
  CHECK(bytes[68] == 0);  // reserved
  CHECK(bytes[71] == 0);

  // On this (little-endian) host the C struct overlays the bytes.
  travd_udp_header overlay{};
  std::memcpy(&overlay, bytes.data(), sizeof(overlay));
  CHECK(overlay.magic == TRAVD_UDP_MAGIC);
  CHECK(overlay.map_sequence == header.map_sequence);
  CHECK(overlay.origin_x_mm == -800);
  CHECK(overlay.stream_id == header.stream_id);
  CHECK(overlay.pose_state == header.pose_state);

  const auto back = travd::udp::read_header(bytes);
  CHECK(back.map_sequence == header.map_sequence);
  CHECK(back.capture_timestamp_ns == header.capture_timestamp_ns);
  CHECK(back.chunk_index == header.chunk_index);
  CHECK(back.window_height_cells == header.window_height_cells);
  CHECK(back.origin_x_mm == -800);
  CHECK(back.origin_y_mm == header.origin_y_mm);
  CHECK(back.degraded_bits == header.degraded_bits);
  CHECK(back.crc32 == header.crc32);
  CHECK(back.pose_state == header.pose_state);

  // A datagram from a sender of the first version-1 header (64 bytes, no
  // pose_state) still reads, pose_state 0 ("not reported").
  bytes[6] = 64;
  CHECK(travd::udp::read_header(std::span<const std::uint8_t>(bytes).first(64)).pose_state == 0);
  CHECK(travd::udp::read_header(bytes).pose_state == 0);
}

TEST_CASE("the crc32 field is CRC-32/IEEE of the datagram with the field zeroed", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(30, 20, 7);
  encoder.encode(map, {Eigen::Vector2d(0.5, -0.3), 1, 0, 1});
  for (std::size_t k = 0; k < encoder.datagram_count(); ++k) {
    const auto datagram = encoder.datagram(k);
    std::vector<std::uint8_t> zeroed(datagram.begin(), datagram.end());
    std::memset(zeroed.data() + TRAVD_UDP_CRC32_OFFSET, 0, 4);
    CHECK(travd::udp::read_header(datagram).crc32 == travd::crc32_ieee(zeroed));
  }
}

TEST_CASE("encode then reassemble gives the exact window, in any chunk order", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(64, 48, 0xABCD);
  const Eigen::Vector2d centre(0.5, -0.3);  // cell (12, -8)
  encoder.encode(map, {centre, 123456789ull, 0x5u, 42, 0x04000802u});
  // 64 x 48 = 3072 cells = 8 full datagrams of 350 + one of 272.
  REQUIRE(encoder.datagram_count() == 9);
  CHECK(encoder.datagram(8).size() == 72 + 272 * 4);

  MapReassembler reassembler;
  for (std::size_t k = encoder.datagram_count(); k-- > 1;) {
    CHECK(reassembler.feed(encoder.datagram(k)) == MapReassembler::Result::kAccepted);
  }
  REQUIRE(reassembler.feed(encoder.datagram(0)) == MapReassembler::Result::kCompleted);
  const auto& received = reassembler.last_map();
  CHECK(received.map_sequence == 42);
  CHECK(received.capture_timestamp_ns == 123456789ull);
  CHECK(received.degraded_bits == 0x5u);
  CHECK(received.pose_state == 0x04000802u);
  CHECK(received.stream_id == 0xABCD);
  CHECK(received.width_cells == 64);
  CHECK(received.height_cells == 48);
  CHECK(received.cell_size_mm == 40);
  CHECK(received.origin_x_mm == (12 - 32) * 40);
  CHECK(received.origin_y_mm == (-8 - 24) * 40);
  CHECK(count_mismatches(received, 12 - 32, -8 - 24) == 0);
  const auto states = received.cells_per_state();
  CHECK(states[0] > 0);
  CHECK(states[1] > 0);
  CHECK(states[2] > 0);
  CHECK(states[3] > 0);
  CHECK(states[0] + states[1] + states[2] + states[3] == 3072);
  CHECK(reassembler.counters().rejected() == 0);
}

TEST_CASE("a 200x200 window fits datagrams of at most 1472 bytes", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(200, 200, 1);
  encoder.encode(map, {Eigen::Vector2d(0.5, -0.3), 1, 0, 7});
  // 40000 cells / 350 per datagram -> 115 datagrams.
  REQUIRE(encoder.datagram_count() == 115);
  std::size_t cells = 0;
  for (std::size_t k = 0; k < encoder.datagram_count(); ++k) {
    const auto datagram = encoder.datagram(k);
    CHECK(datagram.size() <= 1472);
    const auto header = travd::udp::read_header(datagram);
    CHECK(header.first_cell_index == cells);
    cells += header.cell_count;
  }
  CHECK(cells == 40000);
  MapReassembler reassembler;
  for (std::size_t k = 0; k < encoder.datagram_count(); ++k) (void)reassembler.feed(encoder.datagram(k));
  REQUIRE(reassembler.counters().maps_completed == 1);
  // The window reaches past the observed area, which must read unobserved.
  CHECK(count_mismatches(reassembler.last_map(), 12 - 100, -8 - 100) == 0);
}

TEST_CASE("a corrupted byte is counted as a CRC failure and loses only its map", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(64, 48, 9);
  encoder.encode(map, {Eigen::Vector2d(0.5, -0.3), 5, 0, 1});
  MapReassembler reassembler;
  auto chunk = encoder.mutable_datagram(3);
  chunk[100] ^= 0x10;  // a cell byte
  for (std::size_t k = 0; k < encoder.datagram_count(); ++k) (void)reassembler.feed(encoder.datagram(k));
  CHECK(reassembler.counters().crc_failures == 1);
  CHECK(reassembler.counters().maps_completed == 0);

  chunk[100] ^= 0x10;
  chunk[20] ^= 0x01;  // the timestamp, in the header
  CHECK(reassembler.feed(encoder.datagram(3)) == MapReassembler::Result::kRejected);
  CHECK(reassembler.counters().crc_failures == 2);
  chunk[20] ^= 0x01;
  CHECK(reassembler.feed(encoder.datagram(3)) == MapReassembler::Result::kCompleted);
  CHECK(count_mismatches(reassembler.last_map(), 12 - 32, -8 - 24) == 0);
}

TEST_CASE("the reassembler rejects malformed datagrams and drops stale or incomplete maps", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(30, 30, 3);  // 900 cells = 3 datagrams
  MapReassembler reassembler;

  encoder.encode(map, {Eigen::Vector2d::Zero(), 0, 0, 10});
  std::vector<std::uint8_t> short_datagram(encoder.datagram(0).begin(), encoder.datagram(0).begin() + 63);
  CHECK(reassembler.feed(short_datagram) == MapReassembler::Result::kRejected);
  std::vector<std::uint8_t> truncated(encoder.datagram(0).begin(), encoder.datagram(0).end() - 4);
  CHECK(reassembler.feed(truncated) == MapReassembler::Result::kRejected);
  CHECK(reassembler.counters().bad_length == 2);
  std::vector<std::uint8_t> wrong_magic(encoder.datagram(0).begin(), encoder.datagram(0).end());
  wrong_magic[0] = 'X';
  CHECK(reassembler.feed(wrong_magic) == MapReassembler::Result::kRejected);
  CHECK(reassembler.counters().bad_magic == 1);
  std::vector<std::uint8_t> wrong_version(encoder.datagram(0).begin(), encoder.datagram(0).end());
  wrong_version[4] = 2;
  CHECK(reassembler.feed(wrong_version) == MapReassembler::Result::kRejected);
  CHECK(reassembler.counters().bad_version == 1);

  // Sequence 10 gets two of three chunks, then 11 starts: 10 is abandoned.
  (void)reassembler.feed(encoder.datagram(0));
  (void)reassembler.feed(encoder.datagram(1));
  CHECK(reassembler.feed(encoder.datagram(1)) == MapReassembler::Result::kIgnored);
  CHECK(reassembler.counters().duplicates == 1);
  const std::vector<std::uint8_t> late_chunk_of_10(encoder.datagram(2).begin(), encoder.datagram(2).end());
  encoder.encode(map, {Eigen::Vector2d::Zero(), 0, 0, 11});
  (void)reassembler.feed(encoder.datagram(0));
  CHECK(reassembler.counters().incomplete_dropped == 1);
  CHECK(reassembler.feed(late_chunk_of_10) == MapReassembler::Result::kIgnored);
  CHECK(reassembler.counters().stale == 1);
  (void)reassembler.feed(encoder.datagram(1));
  CHECK(reassembler.feed(encoder.datagram(2)) == MapReassembler::Result::kCompleted);
  CHECK(reassembler.last_map().map_sequence == 11);

  // A restarted sender (new stream id) starts again at a low sequence.
  MapDatagramEncoder restarted(30, 30, 4);
  restarted.encode(map, {Eigen::Vector2d::Zero(), 0, 0, 0});
  for (std::size_t k = 0; k < restarted.datagram_count(); ++k) (void)reassembler.feed(restarted.datagram(k));
  CHECK(reassembler.counters().stream_restarts == 1);
  CHECK(reassembler.counters().maps_completed == 2);
  CHECK(reassembler.last_map().map_sequence == 0);
}

TEST_CASE("loopback: a published map arrives complete and equal to the window", "[udp]") {
  const TraversabilityMap map = make_map();
  LoopbackReceiver receiver;
  travd::udp::UdpSenderConfig config;
  config.host = "127.0.0.1";
  config.port = receiver.port;
  config.width_cells = 120;  // 10800 cells = 31 datagrams, well inside any receive buffer
  config.height_cells = 90;
  travd::udp::UdpMapSender sender(config);
  REQUIRE(sender.datagrams_per_update() == 31);

  CHECK(sender.publish(map, Eigen::Vector2d(0.5, -0.3), 777, 0x2u, 5));
  CHECK(sender.counters().datagrams_sent == 31);
  CHECK(sender.counters().updates_sent == 1);

  MapReassembler reassembler;
  CHECK(receiver.drain(reassembler) == 31);
  REQUIRE(reassembler.counters().maps_completed == 1);
  const auto& received = reassembler.last_map();
  CHECK(received.map_sequence == 5);
  CHECK(received.capture_timestamp_ns == 777);
  CHECK(received.degraded_bits == 0x2u);
  CHECK(received.origin_x_mm == (12 - 60) * 40);
  CHECK(received.origin_y_mm == (-8 - 45) * 40);
  CHECK(count_mismatches(received, 12 - 60, -8 - 45) == 0);

  // After warm-up, publishing allocates nothing.
  const long before = travd::test::allocation_count();
  for (std::uint64_t sequence = 6; sequence < 9; ++sequence) {
    (void)sender.publish(map, Eigen::Vector2d(0.5, -0.3), 778, 0, sequence);
  }
  CHECK(travd::test::allocation_count() == before);
  CHECK(sender.counters().updates_sent == 4);
}

TEST_CASE("decimation 3 sends the first of every three updates", "[udp]") {
  const TraversabilityMap map = make_map();
  LoopbackReceiver receiver;
  travd::udp::UdpSenderConfig config;
  config.host = "127.0.0.1";
  config.port = receiver.port;
  config.decimation = 3;
  config.width_cells = 20;
  config.height_cells = 20;
  travd::udp::UdpMapSender sender(config);
  int sent = 0;
  for (std::uint64_t sequence = 0; sequence < 9; ++sequence) {
    if (sender.publish(map, Eigen::Vector2d::Zero(), sequence * 100, 0, sequence)) ++sent;
  }
  CHECK(sent == 3);
  CHECK(sender.counters().updates_offered == 9);
  CHECK(sender.counters().updates_decimated == 6);
  CHECK(sender.counters().updates_sent == 3);
  MapReassembler reassembler;
  std::vector<std::uint64_t> sequences;
  (void)receiver.drain(reassembler, &sequences);
  CHECK(sequences == std::vector<std::uint64_t>{0, 3, 6});
}

TEST_CASE("a refused destination is counted, never blocks and never throws", "[udp]") {
  std::uint16_t closed_port = 0;
  {
    const LoopbackReceiver gone;  // bind an ephemeral port, then close it
    closed_port = gone.port;
  }
  const TraversabilityMap map = make_map();
  travd::udp::UdpSenderConfig config;
  config.host = "127.0.0.1";
  config.port = closed_port;
  config.width_cells = 10;
  config.height_cells = 10;
  travd::udp::UdpMapSender sender(config);
  const auto start = std::chrono::steady_clock::now();
  (void)sender.publish(map, Eigen::Vector2d::Zero(), 0, 0, 0);
  CHECK(sender.counters().errors_refused == 0);  // the ICMP reply comes after the first datagram
  (void)sender.publish(map, Eigen::Vector2d::Zero(), 0, 0, 1);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  CHECK(sender.counters().errors_refused >= 1);
  CHECK(sender.counters().last_errno == ECONNREFUSED);
  CHECK(sender.counters().updates_sent + sender.counters().updates_dropped == 2);
  CHECK(elapsed < std::chrono::milliseconds(500));  // a blocking send would hang here
}

TEST_CASE("start-up errors name the address", "[udp]") {
  auto error_of = [](const std::string& host, std::uint16_t port, std::uint32_t decimation) -> std::string {
    try {
      travd::udp::UdpMapSender sender(host, port, decimation);
    } catch (const travd::InputError& error) {
      return error.what();
    }
    return "no error";
  };
  CHECK_THAT(error_of("300.1.2.3", 7000, 1), Catch::StartsWith("300.1.2.3:7000: not a numeric"));
  CHECK_THAT(error_of("motor-controller", 7000, 1), Catch::StartsWith("motor-controller:7000: not a numeric"));
  CHECK_THAT(error_of("127.0.0.1", 0, 1), Catch::StartsWith("127.0.0.1:0: "));
  CHECK_THAT(error_of("127.0.0.1", 7000, 0), Catch::Contains("decimation"));
  CHECK(error_of("127.0.0.1", 7000, 1) == "no error");
  // IPv6 only where the host has it (some containers do not).
  const int probe = ::socket(AF_INET6, SOCK_DGRAM, 0);
  if (probe >= 0) {
    sockaddr_in6 loopback{};
    loopback.sin6_family = AF_INET6;
    loopback.sin6_addr = in6addr_loopback;
    const bool has_ipv6_loopback = ::bind(probe, reinterpret_cast<const sockaddr*>(&loopback), sizeof(loopback)) == 0;
    ::close(probe);
    if (has_ipv6_loopback) CHECK(error_of("::1", 7000, 1) == "no error");
  }
  CHECK_THAT(error_of("::g", 7000, 1), Catch::StartsWith("[::g]:7000: not a numeric"));
}

TEST_CASE("datagrams with the first 64-byte version-1 header still reassemble, pose_state 0", "[udp]") {
  const TraversabilityMap map = make_map();
  MapDatagramEncoder encoder(64, 48, 3);
  encoder.encode(map, {Eigen::Vector2d(0.5, -0.3), 77, 0x2u, 5, 0x04000802u});
  MapReassembler reassembler;
  MapReassembler::Result last = MapReassembler::Result::kAccepted;
  for (std::size_t k = 0; k < encoder.datagram_count(); ++k) {
    // Drop pose_state and reserved (bytes 64..71), say header_size 64, sign again.
    const auto sent = encoder.datagram(k);
    std::vector<std::uint8_t> old(sent.begin(), sent.begin() + 64);
    old.insert(old.end(), sent.begin() + 72, sent.end());
    old[6] = 64;
    old[7] = 0;
    travd::store_le32(old.data() + TRAVD_UDP_CRC32_OFFSET, travd::udp::datagram_crc(old));
    last = reassembler.feed(old);
  }
  REQUIRE(last == MapReassembler::Result::kCompleted);
  CHECK(reassembler.last_map().pose_state == 0);
  CHECK(reassembler.last_map().degraded_bits == 0x2u);
  CHECK(count_mismatches(reassembler.last_map(), 12 - 32, -8 - 24) == 0);
  CHECK(reassembler.counters().rejected() == 0);
}
