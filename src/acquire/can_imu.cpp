#include "acquire/can_imu.hpp"

#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/netlink.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include "core/error.hpp"

namespace travd {
namespace {

// A kernel timestamp older than this (or in the future) means the realtime
// clock was stepped between receive and read; the read time is used instead.
constexpr double kMaxPlausibleQueueDelay_s = 10.0;

double seconds(const timespec& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9; }

double clock_s(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return seconds(t);
}

std::string describe_open_failure(const std::string& interface_name, const std::string& step) {
  return "CAN interface '" + interface_name + "': " + step;
}

}  // namespace

CanFrame to_can_frame(std::uint32_t can_id_with_flags, std::uint8_t length_bytes,
                      const std::array<std::uint8_t, 8>& data) noexcept {
  CanFrame frame;
  frame.extended_id = (can_id_with_flags & CAN_EFF_FLAG) != 0;
  frame.remote_request = (can_id_with_flags & CAN_RTR_FLAG) != 0;
  frame.id = can_id_with_flags & (frame.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.length_bytes = length_bytes;
  std::copy_n(data.begin(), std::min<std::size_t>(length_bytes, frame.data.size()), frame.data.begin());
  return frame;
}

// std::system_error appends ": <strerror text>" to what().
CanOpenError::CanOpenError(std::string interface_name, const std::string& step, int error_number)
    : std::system_error(std::error_code(error_number, std::generic_category()),
                        describe_open_failure(interface_name, step) + " (errno " + std::to_string(error_number) + ")"),
      interface_name_(std::move(interface_name)) {}

const char* to_string(CanErrorClass error_class) {
  switch (error_class) {
    case CanErrorClass::kTxTimeout: return "tx-timeout";
    case CanErrorClass::kLostArbitration: return "lost-arbitration";
    case CanErrorClass::kController: return "controller";
    case CanErrorClass::kProtocol: return "protocol";
    case CanErrorClass::kTransceiver: return "transceiver";
    case CanErrorClass::kNoAck: return "no-ack";
    case CanErrorClass::kBusOff: return "bus-off";
    case CanErrorClass::kBusError: return "bus-error";
    case CanErrorClass::kRestarted: return "restarted";
    case CanErrorClass::kErrorCounter: return "error-counter";
  }
  return "unknown";
}

const char* to_string(CanControllerState state) {
  switch (state) {
    case CanControllerState::kUnavailable: return "unavailable";
    case CanControllerState::kErrorActive: return "error-active";
    case CanControllerState::kErrorWarning: return "error-warning";
    case CanControllerState::kErrorPassive: return "error-passive";
    case CanControllerState::kBusOff: return "bus-off";
    case CanControllerState::kStopped: return "stopped";
    case CanControllerState::kSleeping: return "sleeping";
  }
  return "unknown";
}

void count_can_error_frame(std::uint32_t can_id_with_flags, const std::array<std::uint8_t, 8>& data,
                           CanErrorFrameCounters& counters) noexcept {
  ++counters.error_frames;
  // CanErrorClass follows the bit order of CAN_ERR_TX_TIMEOUT .. CAN_ERR_CNT.
  static_assert(CAN_ERR_TX_TIMEOUT == 1u << static_cast<unsigned>(CanErrorClass::kTxTimeout));
  static_assert(CAN_ERR_BUSOFF == 1u << static_cast<unsigned>(CanErrorClass::kBusOff));
  static_assert(CAN_ERR_CNT == 1u << static_cast<unsigned>(CanErrorClass::kErrorCounter));
  for (std::size_t bit = 0; bit < kCanErrorClassCount; ++bit) {
    if ((can_id_with_flags & (1u << bit)) != 0) ++counters.by_class[bit];
  }
  if ((can_id_with_flags & CAN_ERR_CNT) != 0) {
    counters.have_error_counts = true;
    counters.last_tx_error_count = data[6];
    counters.last_rx_error_count = data[7];
  }
}

CanControllerDiagnostics query_can_controller(const std::string& interface_name) noexcept {
  CanControllerDiagnostics out;
  int state = 0;
  if (can_get_state(interface_name.c_str(), &state) == 0) {
    switch (state) {
      case CAN_STATE_ERROR_ACTIVE: out.state = CanControllerState::kErrorActive; break;
      case CAN_STATE_ERROR_WARNING: out.state = CanControllerState::kErrorWarning; break;
      case CAN_STATE_ERROR_PASSIVE: out.state = CanControllerState::kErrorPassive; break;
      case CAN_STATE_BUS_OFF: out.state = CanControllerState::kBusOff; break;
      case CAN_STATE_STOPPED: out.state = CanControllerState::kStopped; break;
      case CAN_STATE_SLEEPING: out.state = CanControllerState::kSleeping; break;
      default: out.state = CanControllerState::kUnavailable; break;
    }
  }
  can_berr_counter counters{};
  if (can_get_berr_counter(interface_name.c_str(), &counters) == 0) {
    out.error_counters_available = true;
    out.tx_error_count = counters.txerr;
    out.rx_error_count = counters.rxerr;
  }
  return out;
}

CanImuReader::CanImuReader(const CanImuConfig& config)
    : config_(config),
      decoder_(config.xsens),
      estimator_(config.gravity),
      published_estimator_(estimator_) {
  const std::string& name = config_.interface_name;
  if (name.empty() || name.size() >= IFNAMSIZ) {
    throw InputError("CanImuConfig", "key 'interface_name': '" + name + "' is not a valid interface name (1.." +
                                         std::to_string(IFNAMSIZ - 1) + " characters)");
  }
  if (config_.poll_timeout_ms < 0 || config_.max_frames_per_poll <= 0) {
    throw InputError("CanImuConfig", "key 'poll_timeout_ms'/'max_frames_per_poll': must be >= 0 / > 0");
  }

  socket_fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (socket_fd_ < 0) {
    throw CanOpenError(name, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed", errno);
  }
  const auto fail = [&](const std::string& step) {
    const int error_number = errno;
    ::close(socket_fd_);
    socket_fd_ = -1;
    throw CanOpenError(name, step + " failed", error_number);
  };
  const auto set_option = [&](int level, int option, const void* value, socklen_t size, const char* what) {
    if (::setsockopt(socket_fd_, level, option, value, size) != 0) fail(std::string("setsockopt(") + what + ")");
  };

  if (config_.kernel_id_filters) {
    // Exact standard-id data frames: the mask includes the EFF and RTR bits,
    // so extended frames with the same low bits and remote requests never
    // reach user space.
    const canid_t mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    const std::array<can_filter, 4> filters{{{config_.xsens.acceleration_id, mask},
                                             {config_.xsens.quaternion_id, mask},
                                             {config_.xsens.sample_time_id, mask},
                                             {config_.xsens.status_word_id, mask}}};
    set_option(SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(), static_cast<socklen_t>(sizeof(filters)),
               "CAN_RAW_FILTER");
  }
  const can_err_mask_t error_mask = CAN_ERR_MASK;
  set_option(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask), "CAN_RAW_ERR_FILTER");
  const int on = 1;
  set_option(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on), "SO_TIMESTAMPNS");
  set_option(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on), "SO_RXQ_OVFL");

  const unsigned index = ::if_nametoindex(name.c_str());
  if (index == 0) fail("if_nametoindex");
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (::bind(socket_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) fail("bind");
}

CanImuReader::~CanImuReader() {
  if (socket_fd_ >= 0) ::close(socket_fd_);
}

double CanImuReader::monotonic_now_s() { return clock_s(CLOCK_MONOTONIC); }

CanImuReader::ReadOutcome CanImuReader::read_one() {
  can_frame raw{};
  iovec io{&raw, sizeof(raw)};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))> control{};
  msghdr message{};
  message.msg_iov = &io;
  message.msg_iovlen = 1;
  message.msg_control = control.data();
  message.msg_controllen = control.size();

  const ssize_t received = ::recvmsg(socket_fd_, &message, MSG_DONTWAIT);
  const int error_number = errno;
  if (received < 0) {
    if (error_number == EAGAIN || error_number == EWOULDBLOCK || error_number == EINTR) {
      return ReadOutcome::kNothingQueued;
    }
    const std::lock_guard lock(mutex_);
    ++socket_counters_.read_errors;
    socket_counters_.last_errno = error_number;
    return ReadOutcome::kFailed;
  }

  const double mono_now_s = clock_s(CLOCK_MONOTONIC);
  double receive_time_s = mono_now_s;
  bool timed_by_kernel = false;
  bool have_drop_count = false;
  std::uint32_t drop_count = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
      // The kernel stamps with CLOCK_REALTIME, which can be stepped; keep
      // only the queueing delay and express it on the monotonic clock.
      const double queue_delay_s = clock_s(CLOCK_REALTIME) - seconds(stamp);
      if (queue_delay_s >= 0.0 && queue_delay_s <= kMaxPlausibleQueueDelay_s) {
        receive_time_s = mono_now_s - queue_delay_s;
        timed_by_kernel = true;
      }
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::memcpy(&drop_count, CMSG_DATA(c), sizeof(drop_count));
      have_drop_count = true;
    }
  }

  const std::lock_guard lock(mutex_);
  if (have_drop_count) socket_counters_.kernel_dropped_frames = drop_count;
  if (static_cast<std::size_t>(received) != sizeof(raw) || (message.msg_flags & MSG_TRUNC) != 0) {
    ++socket_counters_.short_reads;
    return ReadOutcome::kFrame;
  }
  if (!timed_by_kernel) ++socket_counters_.frames_timed_at_read;
  std::array<std::uint8_t, 8> data{};
  std::copy_n(raw.data, data.size(), data.begin());
  if ((raw.can_id & CAN_ERR_FLAG) != 0) {
    count_can_error_frame(raw.can_id, data, error_counters_);
    return ReadOutcome::kFrame;
  }
  ++socket_counters_.frames_received;
  const XsensMessage decoded = decoder_.decode(to_can_frame(raw.can_id, raw.len, data));
  estimator_.update(decoded, receive_time_s);
  if (std::holds_alternative<XsensQuaternion>(decoded) || std::holds_alternative<XsensAcceleration>(decoded)) {
    last_gravity_message_s_.store(receive_time_s, std::memory_order_relaxed);
  }
  published_estimator_.back() = estimator_;
  published_estimator_.publish();
  return ReadOutcome::kFrame;
}

int CanImuReader::poll_once(int timeout_ms) {
  pollfd request{socket_fd_, POLLIN, 0};
  const int ready = ::poll(&request, 1, std::max(0, timeout_ms));
  if (ready < 0) {
    const int error_number = errno;
    if (error_number != EINTR) {
      const std::lock_guard lock(mutex_);
      ++socket_counters_.read_errors;
      socket_counters_.last_errno = error_number;
    }
    return 0;
  }
  if (ready == 0) return 0;
  // POLLERR also lands here: recvmsg then reports (and clears) the socket error.
  int handled = 0;
  while (handled < config_.max_frames_per_poll) {
    const ReadOutcome outcome = read_one();
    if (outcome != ReadOutcome::kFrame) break;
    ++handled;
  }
  return handled;
}

void CanImuReader::run(const std::stop_token& stop) {
  while (!stop.stop_requested()) poll_once(config_.poll_timeout_ms);
}

GravityEstimate CanImuReader::gravity(double now_s) const {
  const std::lock_guard lock(mutex_);
  return estimator_.estimate(now_s);
}

GravityEstimate CanImuReader::gravity_lock_free(double now_s) { return published_estimator_.latest().estimate(now_s); }

CanImuStatus CanImuReader::status(double now_s) const {
  const std::lock_guard lock(mutex_);
  CanImuStatus out;
  out.gravity = estimator_.estimate(now_s);
  out.decoder = decoder_.counters();
  out.estimator = estimator_.counters();
  out.socket = socket_counters_;
  out.error_frames = error_counters_;
  return out;
}

}  // namespace travd
