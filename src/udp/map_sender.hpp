// UDP map output, the sender: one socket that publishes map windows to the
// motor controller.
//
// Purpose: put a robot-centred window of the fused TraversabilityMap on the
// wire (datagrams of udp/map_wire.hpp, layout include/travd/travd_udp.h)
// from the daemon's publishing thread, without ever holding it up.
//
// Contract:
// - UdpMapSender owns one non-blocking, connected UDP socket to a numeric
//   IPv4/IPv6 address (no DNS at start-up). Its constructor throws InputError
//   naming "host:port" for any start-up problem (bad port, decimation or
//   window, address, socket, connect).
// - The window is sized once (constructor) and every buffer with it.
// - publish() never blocks, never throws and never allocates: every send
//   failure is counted by errno class in UdpSenderCounters and the update is
//   dropped. One update is one sendmmsg() burst (more for > 1024 chunks).
// - Each sender picks a random stream_id, so receivers can tell a restart.
// - Not thread-safe: one thread publishes.
#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuse/traversability_map.hpp"
#include "udp/map_wire.hpp"

namespace travd::udp {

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

// The [udp] table of the config file is this struct (src/config), keys by
// member name; [udp] enabled is the daemon's (whether it builds a sender).
struct UdpSenderConfig {
  std::string host = "127.0.0.1";  // numeric IPv4 or IPv6 address (no DNS at start-up)
  std::uint16_t port = 47200;
  // Send every decimation-th update, starting with the first.
  std::uint32_t decimation = 1;
  // The window, centred on the camera.
  std::uint16_t width_cells = 200;
  std::uint16_t height_cells = 200;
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
               std::uint32_t degraded_bits, std::uint64_t map_sequence, std::uint32_t pose_state = 0);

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

}  // namespace travd::udp
