#include "udp/map_sender.hpp"

#include <netdb.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <random>

#include "core/error.hpp"

namespace travd::udp {
namespace {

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
  if (config.width_cells == 0 || config.height_cells == 0) fail("udp map window must not be empty");
  if (chunks_for(config.width_cells, config.height_cells) > std::numeric_limits<std::uint16_t>::max()) {
    fail("udp map window needs more than 65535 datagrams");
  }
  return config;
}

}  // namespace

UdpMapSender::UdpMapSender(const UdpSenderConfig& config)
    : destination_(describe_destination(checked(config).host, config.port)),
      decimation_(config.decimation),
      encoder_(config.width_cells, config.height_cells, random_stream_id()) {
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
                           std::uint64_t capture_timestamp_ns, std::uint32_t degraded_bits, std::uint64_t map_sequence,
                           std::uint32_t pose_state) {
  ++counters_.updates_offered;
  const bool due = publish_calls_ % decimation_ == 0;
  ++publish_calls_;
  if (!due) {
    ++counters_.updates_decimated;
    return false;
  }
  encoder_.encode(map, {window_centre_m, capture_timestamp_ns, degraded_bits, map_sequence, pose_state});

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

}  // namespace travd::udp
