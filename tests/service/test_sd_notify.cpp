// ServiceNotifier against a real AF_UNIX datagram socket standing in for
// systemd's notify socket, and WatchdogGate with explicit times.
#include <catch2/catch.hpp>

#include "service/sd_notify.hpp"

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

using travd::service::ServiceNotifier;
using travd::service::WatchdogGate;
using namespace std::chrono_literals;

namespace {

// Restores the notify/watchdog variables so test cases do not leak into each other.
struct EnvGuard {
  EnvGuard() { clear(); }
  ~EnvGuard() { clear(); }
  EnvGuard(const EnvGuard&) = delete;
  EnvGuard& operator=(const EnvGuard&) = delete;
  static void clear() {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
  }
};

struct Datagram {
  std::string payload;
  std::optional<pid_t> sender_pid;
};

// A bound datagram socket that plays systemd's part. Abstract names start
// with '@' in NOTIFY_SOCKET and with a NUL byte in sun_path.
class FakeNotifySocket {
 public:
  explicit FakeNotifySocket(bool abstract_name) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd_ >= 0);
    const int on = 1;
    // Ask for the sender's credentials, as PID 1 does to enforce NotifyAccess=main.
    REQUIRE(setsockopt(fd_, SOL_SOCKET, SO_PASSCRED, &on, sizeof on) == 0);
    timeval timeout{};
    timeout.tv_sec = 1;
    REQUIRE(setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout) == 0);

    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    socklen_t length = 0;
    if (abstract_name) {
      const std::string name = "travd-test-notify-" + std::to_string(getpid()) + "-" +
                               std::to_string(++instance_counter_);
      address.sun_path[0] = '\0';
      std::memcpy(address.sun_path + 1, name.data(), name.size());
      length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
      notify_socket_ = "@" + name;
    } else {
      char dir_template[] = "/tmp/travd-notify-XXXXXX";
      REQUIRE(mkdtemp(dir_template) != nullptr);
      dir_ = dir_template;
      path_ = dir_ + "/notify";
      REQUIRE(path_.size() < sizeof address.sun_path);
      std::memcpy(address.sun_path, path_.c_str(), path_.size() + 1);
      length = static_cast<socklen_t>(sizeof address);
      notify_socket_ = path_;
    }
    REQUIRE(bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) == 0);
  }
  ~FakeNotifySocket() {
    if (fd_ >= 0) close(fd_);
    if (!path_.empty()) unlink(path_.c_str());
    if (!dir_.empty()) rmdir(dir_.c_str());
  }
  FakeNotifySocket(const FakeNotifySocket&) = delete;
  FakeNotifySocket& operator=(const FakeNotifySocket&) = delete;

  [[nodiscard]] const std::string& notify_socket() const { return notify_socket_; }
  [[nodiscard]] const std::string& dir() const { return dir_; }

  // One datagram, or nullopt when none arrives (blocking up to the timeout,
  // or not at all when dont_wait). Any fds passed along are closed.
  std::optional<Datagram> receive(bool dont_wait = false) {
    std::vector<char> payload(4096);
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(ucred)) + CMSG_SPACE(sizeof(int) * 16)];
    iovec vector{payload.data(), payload.size()};
    msghdr message{};
    message.msg_iov = &vector;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t received = recvmsg(fd_, &message, MSG_CMSG_CLOEXEC | (dont_wait ? MSG_DONTWAIT : 0));
    if (received < 0) return std::nullopt;
    Datagram datagram;
    datagram.payload.assign(payload.data(), static_cast<std::size_t>(received));
    for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr;
         header = CMSG_NXTHDR(&message, header)) {
      if (header->cmsg_level != SOL_SOCKET) continue;
      if (header->cmsg_type == SCM_CREDENTIALS) {
        ucred credentials{};
        std::memcpy(&credentials, CMSG_DATA(header), sizeof credentials);
        datagram.sender_pid = credentials.pid;
      } else if (header->cmsg_type == SCM_RIGHTS) {
        const std::size_t fd_bytes = header->cmsg_len - CMSG_LEN(0);
        for (std::size_t i = 0; i < fd_bytes / sizeof(int); ++i) {
          int passed_fd = -1;
          std::memcpy(&passed_fd, CMSG_DATA(header) + i * sizeof(int), sizeof(int));
          close(passed_fd);
        }
      }
    }
    return datagram;
  }

 private:
  static inline int instance_counter_ = 0;
  int fd_ = -1;
  std::string dir_;
  std::string path_;
  std::string notify_socket_;
};

void expect_datagram(FakeNotifySocket& sink, const std::string& expected) {
  const auto datagram = sink.receive();
  REQUIRE(datagram.has_value());
  CHECK(datagram->payload == expected);
  REQUIRE(datagram->sender_pid.has_value());
  CHECK(*datagram->sender_pid == getpid());
}

void exercise_life_cycle(FakeNotifySocket& sink) {
  REQUIRE(setenv("NOTIFY_SOCKET", sink.notify_socket().c_str(), 1) == 0);
  ServiceNotifier notifier;
  REQUIRE(notifier.enabled());

  notifier.ready();
  expect_datagram(sink, "READY=1");
  notifier.status("mapping, 30 Hz");
  expect_datagram(sink, "STATUS=mapping, 30 Hz");
  notifier.watchdog_ping();
  expect_datagram(sink, "WATCHDOG=1");
  notifier.stopping();
  expect_datagram(sink, "STOPPING=1");

  CHECK(notifier.sent_count() == 4);
  CHECK(notifier.error_count() == 0);
  CHECK(notifier.last_errno() == 0);
  CHECK_FALSE(sink.receive(true).has_value());
}

}  // namespace

TEST_CASE("notifier sends exact datagrams to a filesystem socket", "[unit][service]") {
  EnvGuard env;
  FakeNotifySocket sink(false);
  exercise_life_cycle(sink);
}

TEST_CASE("notifier sends exact datagrams to an abstract socket (@name)", "[unit][service]") {
  EnvGuard env;
  FakeNotifySocket sink(true);
  exercise_life_cycle(sink);
}

TEST_CASE("status text is truncated and cannot inject assignments", "[unit][service]") {
  EnvGuard env;
  FakeNotifySocket sink(false);
  REQUIRE(setenv("NOTIFY_SOCKET", sink.notify_socket().c_str(), 1) == 0);
  ServiceNotifier notifier;

  notifier.status("ok\nREADY=1");
  expect_datagram(sink, "STATUS=ok READY=1");

  const std::string long_text(ServiceNotifier::kMaxStatusBytes + 50, 'x');
  notifier.status(long_text);
  expect_datagram(sink, "STATUS=" + long_text.substr(0, ServiceNotifier::kMaxStatusBytes));
  CHECK(notifier.sent_count() == 2);
}

TEST_CASE("without NOTIFY_SOCKET the notifier is disabled and silent", "[unit][service]") {
  EnvGuard env;
  FakeNotifySocket sink(false);
  ServiceNotifier notifier;  // constructed while NOTIFY_SOCKET is unset
  CHECK_FALSE(notifier.enabled());

  // Setting the variable afterwards must not wake it up: enabled() is fixed at construction.
  REQUIRE(setenv("NOTIFY_SOCKET", sink.notify_socket().c_str(), 1) == 0);
  notifier.ready();
  notifier.status("x");
  notifier.watchdog_ping();
  notifier.stopping();
  CHECK_FALSE(sink.receive(true).has_value());
  CHECK(notifier.sent_count() == 0);
  CHECK(notifier.error_count() == 0);
}

TEST_CASE("a NOTIFY_SOCKET pointing nowhere counts errors and keeps errno", "[unit][service]") {
  EnvGuard env;
  FakeNotifySocket sink(false);  // only for its temp dir
  const std::string missing = sink.dir() + "/nobody-listens-here";
  REQUIRE(setenv("NOTIFY_SOCKET", missing.c_str(), 1) == 0);
  ServiceNotifier notifier;
  REQUIRE(notifier.enabled());

  CHECK_NOTHROW(notifier.ready());
  CHECK_NOTHROW(notifier.watchdog_ping());
  CHECK(notifier.error_count() == 2);
  CHECK(notifier.sent_count() == 0);
  CHECK(notifier.last_errno() == ENOENT);
}

TEST_CASE("an invalid NOTIFY_SOCKET value is an error, not a crash", "[unit][service]") {
  EnvGuard env;
  REQUIRE(setenv("NOTIFY_SOCKET", "relative/socket", 1) == 0);
  ServiceNotifier notifier;
  CHECK_NOTHROW(notifier.ready());
  CHECK(notifier.error_count() == 1);
  CHECK(notifier.last_errno() == EINVAL);
}

TEST_CASE("watchdog interval comes from WATCHDOG_USEC for our pid only", "[unit][service]") {
  EnvGuard env;
  const ServiceNotifier notifier;
  CHECK_FALSE(notifier.watchdog_interval().has_value());

  REQUIRE(setenv("WATCHDOG_USEC", "2000000", 1) == 0);
  CHECK(notifier.watchdog_interval() == std::optional<std::chrono::microseconds>(2s));

  REQUIRE(setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1) == 0);
  CHECK(notifier.watchdog_interval() == std::optional<std::chrono::microseconds>(2s));

  // The watchdog belongs to the main process; a child that inherited the env must not ping.
  REQUIRE(setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1) == 0);
  CHECK_FALSE(notifier.watchdog_interval().has_value());

  REQUIRE(setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1) == 0);
  REQUIRE(setenv("WATCHDOG_USEC", "two seconds", 1) == 0);
  CHECK_FALSE(notifier.watchdog_interval().has_value());

  // The notifier must not consume the variables: a second query still sees them.
  REQUIRE(setenv("WATCHDOG_USEC", "1500", 1) == 0);
  CHECK(notifier.watchdog_interval() == std::optional<std::chrono::microseconds>(1500us));
  CHECK(notifier.watchdog_interval() == std::optional<std::chrono::microseconds>(1500us));
}

TEST_CASE("watchdog gate pings at half the interval, measured from the last ping", "[unit][service]") {
  const WatchdogGate::Clock::time_point t0{10s};
  WatchdogGate gate(2s);
  CHECK(gate.ping_period() == 1s);

  CHECK(gate.should_ping(t0));               // first publish pings at once
  CHECK_FALSE(gate.should_ping(t0 + 1us));
  CHECK_FALSE(gate.should_ping(t0 + 600ms));
  CHECK_FALSE(gate.should_ping(t0 + 999999us));
  CHECK(gate.should_ping(t0 + 1s));          // exactly half the interval
  CHECK_FALSE(gate.should_ping(t0 + 1500ms));
  CHECK(gate.should_ping(t0 + 2100ms));
  // The next ping is due from 2.1 s (the last true), not from 1.5 s (the last call).
  CHECK_FALSE(gate.should_ping(t0 + 3s));
  CHECK(gate.should_ping(t0 + 3100ms));
}

TEST_CASE("watchdog gate: a stall stops pings, a time going back never pings", "[unit][service]") {
  const WatchdogGate::Clock::time_point t0{5s};
  WatchdogGate gate(400ms);
  REQUIRE(gate.should_ping(t0));
  CHECK_FALSE(gate.should_ping(t0 - 1s));
  // After a stall (no publishes for 10 s) the first publish pings again at once.
  CHECK(gate.should_ping(t0 + 10s));
  CHECK_FALSE(gate.should_ping(t0 + 10s + 199ms));
  CHECK(gate.should_ping(t0 + 10s + 200ms));
}

TEST_CASE("watchdog gate with the watchdog off never pings", "[unit][service]") {
  const WatchdogGate::Clock::time_point t0{1s};
  WatchdogGate off(0us);
  CHECK_FALSE(off.should_ping(t0));
  CHECK_FALSE(off.should_ping(t0 + 1h));
  WatchdogGate negative(-5s);
  CHECK_FALSE(negative.should_ping(t0));

  // The smallest positive interval still pings on every publish.
  WatchdogGate tiny(1us);
  CHECK(tiny.should_ping(t0));
  CHECK(tiny.should_ping(t0));
}
