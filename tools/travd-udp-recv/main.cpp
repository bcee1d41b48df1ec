// travd-udp-recv: listens for travd's UDP map output (include/travd/travd_udp.h)
// and prints one line per complete map: sequence, chunks, window, cells per
// state, and the receiver's running error counts (CRC failures, other bad
// datagrams, incomplete and stale sequences). For bench checks of the link to
// the motor controller. Exits 0 after --count maps or on SIGINT/SIGTERM (with
// a summary), 1 when the socket cannot be opened.
#include <CLI/CLI.hpp>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#include "travd_version.h"
#include "udp/map_reassembler.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Returns the bound socket, or -errno (-EINVAL for a bad address).
int open_receiver(const std::string& bind_address, std::uint16_t port, int& granted_receive_buffer) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
  addrinfo* resolved = nullptr;
  const std::string port_text = std::to_string(port);
  if (::getaddrinfo(bind_address.c_str(), port_text.c_str(), &hints, &resolved) != 0 || resolved == nullptr) {
    return -EINVAL;
  }
  const int fd = ::socket(resolved->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    const int error = errno;
    ::freeaddrinfo(resolved);
    return -error;
  }
  // A 200x200 window arrives as a burst of 115 datagrams; the default
  // receive buffer (net.core.rmem_default) can overflow before we read.
  const int wanted = 4 << 20;
  (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &wanted, sizeof(wanted));
  socklen_t size = sizeof(granted_receive_buffer);
  (void)::getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &granted_receive_buffer, &size);
  const int bound = ::bind(fd, resolved->ai_addr, resolved->ai_addrlen);
  const int error = errno;
  ::freeaddrinfo(resolved);
  if (bound != 0) {
    ::close(fd);
    return -error;
  }
  return fd;
}

void print_counters(const travd::udp::ReassemblyCounters& c) {
  std::printf("datagrams=%llu maps=%llu crc_failures=%llu bad_length=%llu bad_magic=%llu bad_version=%llu "
              "bad_header_size=%llu bad_layout=%llu stale=%llu duplicates=%llu incomplete=%llu stream_restarts=%llu\n",
              static_cast<unsigned long long>(c.datagrams), static_cast<unsigned long long>(c.maps_completed),
              static_cast<unsigned long long>(c.crc_failures), static_cast<unsigned long long>(c.bad_length),
              static_cast<unsigned long long>(c.bad_magic), static_cast<unsigned long long>(c.bad_version),
              static_cast<unsigned long long>(c.bad_header_size), static_cast<unsigned long long>(c.bad_layout),
              static_cast<unsigned long long>(c.stale), static_cast<unsigned long long>(c.duplicates),
              static_cast<unsigned long long>(c.incomplete_dropped), static_cast<unsigned long long>(c.stream_restarts));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"travd-udp-recv: receive travd's UDP map output and print per-map statistics"};
  app.set_version_flag("--version", std::string("travd-udp-recv ") + TRAVD_VERSION_FULL);
  std::uint16_t port = 0;
  std::string bind_address = "0.0.0.0";
  std::uint64_t count = 0;
  app.add_option("-p,--port", port, "UDP port to listen on")->required()->check(CLI::Range(1, 65535));
  app.add_option("--bind", bind_address, "numeric local address to bind")->capture_default_str();
  app.add_option("-n,--count", count, "exit after this many complete maps (0 = until interrupted)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  int receive_buffer_bytes = 0;
  const int fd = open_receiver(bind_address, port, receive_buffer_bytes);
  if (fd < 0) {
    std::fprintf(stderr, "travd-udp-recv: %s:%u: %s\n", bind_address.c_str(), static_cast<unsigned>(port),
                 fd == -EINVAL ? "not a numeric IPv4/IPv6 address" : std::strerror(-fd));
    return 1;
  }
  // No SA_RESTART, so a signal wakes poll() and we can print the summary.
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::printf("listening on %s:%u (receive buffer %d bytes)\n", bind_address.c_str(), static_cast<unsigned>(port),
              receive_buffer_bytes);
  std::fflush(stdout);

  travd::udp::MapReassembler reassembler;
  std::array<std::uint8_t, 65536> buffer{};  // larger than any UDP payload, so nothing is truncated
  std::uint64_t maps = 0;
  std::uint64_t crc_failures_at_last_map = 0;
  while (g_stop == 0 && (count == 0 || maps < count)) {
    pollfd waiting{fd, POLLIN, 0};
    const int ready = ::poll(&waiting, 1, 500);
    if (ready <= 0) continue;
    const ssize_t received = ::recv(fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (received < 0) continue;
    const auto result = reassembler.feed({buffer.data(), static_cast<std::size_t>(received)});
    if (result != travd::udp::MapReassembler::Result::kCompleted) continue;
    ++maps;
    const auto& map = reassembler.last_map();
    const auto states = map.cells_per_state();
    const auto& counters = reassembler.counters();
    std::printf("seq=%llu chunks=%u window=%ux%u cell=%umm origin=(%d,%d)mm degraded=0x%08x "
                "unobserved=%zu unknown=%zu traversable=%zu non_traversable=%zu "
                "crc_failures=%llu (+%llu) bad=%llu incomplete=%llu stale=%llu pose=%s/%s/%s weak_axes=0x%02x\n",
                static_cast<unsigned long long>(map.map_sequence), static_cast<unsigned>(map.chunk_count),
                static_cast<unsigned>(map.width_cells), static_cast<unsigned>(map.height_cells),
                static_cast<unsigned>(map.cell_size_mm), map.origin_x_mm, map.origin_y_mm, map.degraded_bits,
                states[TRAVD_UDP_CELL_UNOBSERVED], states[TRAVD_UDP_CELL_UNKNOWN], states[TRAVD_UDP_CELL_TRAVERSABLE],
                states[TRAVD_UDP_CELL_NON_TRAVERSABLE], static_cast<unsigned long long>(counters.crc_failures),
                static_cast<unsigned long long>(counters.crc_failures - crc_failures_at_last_map),
                static_cast<unsigned long long>(counters.rejected()),
                static_cast<unsigned long long>(counters.incomplete_dropped),
                static_cast<unsigned long long>(counters.stale),
                travd_pose_source_name(TRAVD_POSE_STATE_SOURCE(map.pose_state)),
                travd_pose_status_name(TRAVD_POSE_STATE_STATUS(map.pose_state)),
                travd_pose_reason_name(TRAVD_POSE_STATE_REASON(map.pose_state)),
                static_cast<unsigned>(TRAVD_POSE_STATE_WEAK_AXES(map.pose_state)));
    std::fflush(stdout);
    crc_failures_at_last_map = counters.crc_failures;
  }
  print_counters(reassembler.counters());
  ::close(fd);
  return 0;
}
