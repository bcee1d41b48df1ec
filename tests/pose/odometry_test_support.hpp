// Test helpers: a loopback UDP sender and odometry datagrams on the test
// host's CLOCK_MONOTONIC.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <thread>
#include <vector>

#include "pose/odometry_datagram.hpp"

namespace travd::pose::test {

inline std::int64_t monotonic_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::array<std::uint8_t, kOdometryDatagramBytes> datagram(std::uint32_t sequence, std::int64_t timestamp_ns,
                                                                 const Eigen::Vector3d& position_m, double yaw_rad,
                                                                 std::uint32_t flags = 0) {
  OdometryMessage m;
  m.sequence = sequence;
  m.flags = flags;
  m.timestamp_ns = static_cast<std::uint64_t>(timestamp_ns);
  m.position_m = position_m;
  m.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  std::array<std::uint8_t, kOdometryDatagramBytes> bytes{};
  encode_odometry(m, bytes);
  return bytes;
}

class LoopbackSender {
 public:
  explicit LoopbackSender(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("socket");
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&to), sizeof(to)) != 0) throw std::runtime_error("connect");
  }
  ~LoopbackSender() { ::close(fd_); }
  LoopbackSender(const LoopbackSender&) = delete;
  LoopbackSender& operator=(const LoopbackSender&) = delete;
  bool send(std::span<const std::uint8_t> bytes) const {
    return ::send(fd_, bytes.data(), bytes.size(), 0) == static_cast<ssize_t>(bytes.size());
  }

 private:
  int fd_ = -1;
};

// Polls until done() or the timeout; returns done().
inline bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout = std::chrono::seconds(3)) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace travd::pose::test
