// A raw CAN socket for the in-VM tests: the IMU's stand-in (send only) or a
// bus monitor (receive). Shared by vm_can_test and vm_daemon_test.
//
// Contract: ok() is false when the socket or the bind failed (the caller
// reports it); send*() return 0 or the errno of the last attempt, retrying
// ENOBUFS for up to 100 ms because vcan has no tx queue to wait on.
#pragma once

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>

#include "acquire/xsens_can.hpp"

namespace travd::vmtest {

class BusSocket {
 public:
  BusSocket(const std::string& interface_name, bool receive) {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_ < 0) return;
    if (!receive) ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0);  // send only
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(::if_nametoindex(interface_name.c_str()));
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~BusSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  BusSocket(const BusSocket&) = delete;
  BusSocket& operator=(const BusSocket&) = delete;

  [[nodiscard]] bool ok() const { return fd_ >= 0; }

  // Returns 0 or errno.
  int send_raw(canid_t can_id, std::uint8_t length, const std::uint8_t* data) const {
    can_frame raw{};
    raw.can_id = can_id;
    raw.len = length;
    if (data != nullptr) std::memcpy(raw.data, data, std::min<std::size_t>(length, 8));
    for (int attempt = 0; attempt < 100; ++attempt) {
      if (::write(fd_, &raw, sizeof(raw)) == static_cast<ssize_t>(sizeof(raw))) return 0;
      if (errno != ENOBUFS) return errno;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // vcan has no tx queue to wait on
    }
    return ENOBUFS;
  }
  int send(const travd::CanFrame& frame) const {
    canid_t id = frame.id;
    if (frame.extended_id) id |= CAN_EFF_FLAG;
    if (frame.remote_request) id |= CAN_RTR_FLAG;
    return send_raw(id, frame.length_bytes, frame.data.data());
  }
  // Frames queued for this socket so far (drains them).
  int drain() const {
    int count = 0;
    can_frame raw{};
    while (::recv(fd_, &raw, sizeof(raw), MSG_DONTWAIT) == static_cast<ssize_t>(sizeof(raw))) ++count;
    return count;
  }

 private:
  int fd_ = -1;
};

}  // namespace travd::vmtest
