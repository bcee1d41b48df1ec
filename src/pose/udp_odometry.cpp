#include "pose/udp_odometry.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace travd::pose {
namespace {

std::int64_t now_ns(clockid_t clock) noexcept {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string describe_endpoint(const std::string& host, std::uint16_t port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

// The poll() timeout only bounds how long a lost wake-up could delay stop();
// the eventfd normally ends the wait at once.
constexpr int kPollTimeoutMs = 50;

}  // namespace

UdpOdometryReceiver::UdpOdometryReceiver(const UdpOdometryConfig& config, PoseHistory& history)
    : history_(history), endpoint_(describe_endpoint(config.listen_host, config.port)) {
  auto fail = [this](const std::string& message) {
    if (socket_fd_ >= 0) ::close(socket_fd_);
    if (wake_fd_ >= 0) ::close(wake_fd_);
    socket_fd_ = wake_fd_ = -1;
    throw InputError(endpoint_, message);
  };
  if (!std::isfinite(config.max_receipt_skew_s) || config.max_receipt_skew_s <= 0.0) {
    fail("max_receipt_skew_s must be finite and > 0");
  }
  max_receipt_skew_ns_ = static_cast<std::int64_t>(config.max_receipt_skew_s * 1e9);
  for (const double limit : {config.max_position_m, config.max_odometry_speed_mps, config.max_odometry_turn_rate_deg_s}) {
    if (!std::isfinite(limit) || limit <= 0.0) {
      fail("max_position_m, max_odometry_speed_mps and max_odometry_turn_rate_deg_s must be finite and > 0");
    }
  }
  max_position_m_ = config.max_position_m;
  max_speed_mps_ = config.max_odometry_speed_mps;
  max_turn_rate_rad_s_ = radians_from_degrees(config.max_odometry_turn_rate_deg_s);

  // Numeric only: DNS could block start-up on a robot whose network is not up.
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
  addrinfo* resolved = nullptr;
  const std::string port_text = std::to_string(config.port);
  const int gai = ::getaddrinfo(config.listen_host.c_str(), port_text.c_str(), &hints, &resolved);
  if (gai != 0 || resolved == nullptr) {
    fail(std::string("odometry listen address is not a numeric IPv4/IPv6 address: ") + ::gai_strerror(gai));
  }
  socket_fd_ = ::socket(resolved->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (socket_fd_ < 0) {
    const int error = errno;
    ::freeaddrinfo(resolved);
    fail(std::string("cannot create odometry UDP socket: ") + std::strerror(error));
  }
  const int bound = ::bind(socket_fd_, resolved->ai_addr, resolved->ai_addrlen);
  const int bind_error = errno;
  ::freeaddrinfo(resolved);
  if (bound != 0) fail(std::string("cannot bind odometry UDP socket: ") + std::strerror(bind_error));
  // The kernel's count of datagrams dropped on a full receive buffer comes
  // with every datagram read: a flood is then visible, not just lost.
  const int on = 1;
  if (::setsockopt(socket_fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) != 0) {
    fail(std::string("setsockopt(SO_RXQ_OVFL) on the odometry UDP socket: ") + std::strerror(errno));
  }

  sockaddr_storage local{};
  socklen_t local_size = sizeof(local);
  if (::getsockname(socket_fd_, reinterpret_cast<sockaddr*>(&local), &local_size) == 0) {
    if (local.ss_family == AF_INET) {
      bound_port_ = ntohs(reinterpret_cast<const sockaddr_in*>(&local)->sin_port);
    } else if (local.ss_family == AF_INET6) {
      bound_port_ = ntohs(reinterpret_cast<const sockaddr_in6*>(&local)->sin6_port);
    }
  }
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) fail(std::string("cannot create eventfd: ") + std::strerror(errno));
}

UdpOdometryReceiver::~UdpOdometryReceiver() {
  stop();
  if (socket_fd_ >= 0) ::close(socket_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void UdpOdometryReceiver::start() {
  if (thread_.joinable()) return;
  stop_requested_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { run(); });
  (void)::pthread_setname_np(thread_.native_handle(), "travd-odom");
}

void UdpOdometryReceiver::stop() noexcept {
  if (!thread_.joinable()) return;
  stop_requested_.store(true, std::memory_order_relaxed);
  const std::uint64_t one = 1;
  (void)!::write(wake_fd_, &one, sizeof(one));
  thread_.join();
  std::uint64_t drained = 0;
  (void)!::read(wake_fd_, &drained, sizeof(drained));
}

void UdpOdometryReceiver::run() noexcept {
  std::array<pollfd, 2> waiting{};
  waiting[0] = {socket_fd_, POLLIN, 0};
  waiting[1] = {wake_fd_, POLLIN, 0};
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    waiting[0].revents = waiting[1].revents = 0;
    const int ready = ::poll(waiting.data(), waiting.size(), kPollTimeoutMs);
    if (ready <= 0) continue;
    // POLLERR too: recv() then takes the pending error and counts it, rather
    // than poll() reporting it again at once forever.
    if ((waiting[0].revents & (POLLIN | POLLERR)) != 0) drain();
  }
}

void UdpOdometryReceiver::drain() noexcept {
  // One byte more than a version-1 datagram would be enough to spot a long
  // one, but MSG_TRUNC reports the true length anyway; the room is for
  // future versions that append fields.
  std::array<std::uint8_t, 1024> buffer{};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(std::uint32_t))> control{};
  while (!stop_requested_.load(std::memory_order_relaxed)) {
    iovec io{buffer.data(), buffer.size()};
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control.data();
    message.msg_controllen = control.size();
    const ssize_t received = ::recvmsg(socket_fd_, &message, MSG_DONTWAIT | MSG_TRUNC);
    if (received < 0) {
      const int error = errno;
      if (error == EAGAIN || error == EWOULDBLOCK) return;
      if (error == EINTR) continue;
      count(receive_errors_);
      last_errno_.store(error, std::memory_order_relaxed);
      return;
    }
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;  // the socket's total since it was created (wraps at 2^32)
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        kernel_drops_.store(drops, std::memory_order_relaxed);
      }
    }
    const auto length = static_cast<std::size_t>(received);
    const std::int64_t monotonic_ns = now_ns(CLOCK_MONOTONIC);
    const std::int64_t realtime_ns = now_ns(CLOCK_REALTIME);
    if (length > buffer.size()) {
      count(bad_length_);
      datagrams_.fetch_add(1, std::memory_order_release);
      continue;
    }
    handle_datagram({buffer.data(), length}, monotonic_ns, realtime_ns);
  }
}

void UdpOdometryReceiver::handle_datagram(std::span<const std::uint8_t> bytes, std::int64_t receipt_monotonic_ns,
                                          std::int64_t receipt_realtime_ns) noexcept {
  count(classify(bytes, receipt_monotonic_ns, receipt_realtime_ns));
  // Counted last and with release, paired with the acquire in counters(): a
  // reader that sees N datagrams sees the verdicts of all N.
  datagrams_.fetch_add(1, std::memory_order_release);
}

std::atomic<std::uint64_t>& UdpOdometryReceiver::classify(std::span<const std::uint8_t> bytes,
                                                          std::int64_t receipt_monotonic_ns,
                                                          std::int64_t receipt_realtime_ns) noexcept {
  OdometryMessage message;
  switch (decode_odometry(bytes, message)) {
    case DecodeResult::kAccepted: break;
    case DecodeResult::kBadLength: return bad_length_;
    case DecodeResult::kBadMagic: return bad_magic_;
    case DecodeResult::kBadVersion: return bad_version_;
    case DecodeResult::kBadHeaderSize: return bad_header_size_;
    case DecodeResult::kBadCrc: return crc_failures_;
    case DecodeResult::kBadFlags: return bad_flags_;
    case DecodeResult::kBadValue: return bad_value_;
    case DecodeResult::kBadTimestamp: return bad_timestamp_;
    case DecodeResult::kBadQuaternion: return bad_quaternion_;
  }
  // Stamps beyond int64 ns (year 2262) are as wrong as zero.
  if (message.timestamp_ns > static_cast<std::uint64_t>(INT64_MAX)) return bad_timestamp_;
  const bool realtime = (message.flags & TRAVD_ODOM_FLAG_REALTIME) != 0;
  std::int64_t monotonic_ns = static_cast<std::int64_t>(message.timestamp_ns);
  if (realtime) monotonic_ns -= receipt_realtime_ns - receipt_monotonic_ns;
  const std::int64_t skew_ns = monotonic_ns - receipt_monotonic_ns;
  if (monotonic_ns <= 0 || skew_ns > max_receipt_skew_ns_ || skew_ns < -max_receipt_skew_ns_) return bad_timestamp_;

  BasePose sample;
  sample.time_s = static_cast<double>(monotonic_ns) * 1e-9;
  sample.position_m = message.position_m;
  sample.orientation = message.orientation;
  if (std::atomic<std::uint64_t>* implausible = check_plausible(sample)) {
    refusing_.store(true, std::memory_order_relaxed);
    note_sequence(message.sequence);
    return *implausible;
  }
  switch (history_.insert(sample)) {
    case InsertResult::kAccepted: break;
    case InsertResult::kOutOfOrder: return out_of_order_;
    case InsertResult::kDuplicate: return duplicates_;
    case InsertResult::kInvalid: return bad_value_;
  }
  if (realtime) count(realtime_stamped_);
  have_accepted_ = true;
  last_accepted_ = sample;
  refusing_.store(false, std::memory_order_relaxed);
  newest_measurement_ns_.store(static_cast<std::uint64_t>(monotonic_ns), std::memory_order_relaxed);
  note_sequence(message.sequence);
  return accepted_;
}

void UdpOdometryReceiver::note_sequence(std::uint32_t sequence) noexcept {
  // Only datagrams that passed the wire checks (accepted, or refused as
  // implausible) move the expected sequence, so a rejected one is not also
  // reported as lost. Unsigned difference handles the wrap.
  if (have_sequence_) {
    const std::uint32_t step = sequence - last_sequence_;
    if (step > 1 && step < 0x80000000u) sequence_gaps_.fetch_add(step - 1, std::memory_order_relaxed);
  }
  have_sequence_ = true;
  last_sequence_ = sequence;
}

std::atomic<std::uint64_t>* UdpOdometryReceiver::check_plausible(const BasePose& sample) noexcept {
  if (sample.position_m.cwiseAbs().maxCoeff() > max_position_m_) {
    return &implausible_position_;
  }
  if (!have_accepted_) return nullptr;
  const double dt_s = sample.time_s - last_accepted_.time_s;
  // Not newer: the history refuses it as out of order or a duplicate.
  if (!(dt_s > 0.0)) return nullptr;
  const double step_m = (sample.position_m - last_accepted_.position_m).norm();
  const double turn_rad = sample.orientation.angularDistance(last_accepted_.orientation);
  if (step_m > max_speed_mps_ * dt_s + kPlausibilitySlack_m ||
      turn_rad > max_turn_rate_rad_s_ * dt_s + radians_from_degrees(kPlausibilitySlack_deg)) {
    return &implausible_motion_;
  }
  return nullptr;
}

OdometryReceiverCounters UdpOdometryReceiver::counters() const noexcept {
  OdometryReceiverCounters c;
  auto get = [](const std::atomic<std::uint64_t>& value) { return value.load(std::memory_order_relaxed); };
  c.datagrams = datagrams_.load(std::memory_order_acquire);  // first: see handle_datagram()
  c.accepted = get(accepted_);
  c.bad_length = get(bad_length_);
  c.bad_magic = get(bad_magic_);
  c.bad_version = get(bad_version_);
  c.bad_header_size = get(bad_header_size_);
  c.crc_failures = get(crc_failures_);
  c.bad_flags = get(bad_flags_);
  c.bad_value = get(bad_value_);
  c.bad_timestamp = get(bad_timestamp_);
  c.bad_quaternion = get(bad_quaternion_);
  c.out_of_order = get(out_of_order_);
  c.duplicates = get(duplicates_);
  c.sequence_gaps = get(sequence_gaps_);
  c.realtime_stamped = get(realtime_stamped_);
  c.receive_errors = get(receive_errors_);
  c.implausible_position = get(implausible_position_);
  c.implausible_motion = get(implausible_motion_);
  c.kernel_drops = get(kernel_drops_);
  c.refusing = refusing_.load(std::memory_order_relaxed);
  c.last_errno = last_errno_.load(std::memory_order_relaxed);
  c.newest_measurement_ns = get(newest_measurement_ns_);
  return c;
}

}  // namespace travd::pose
