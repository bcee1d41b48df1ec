// Reports the daemon's life cycle to systemd (Type=notify) and feeds the
// service watchdog, so systemd knows when `travd run` is really serving maps
// and restarts it when the pipeline stalls.
//
// Contract (ServiceNotifier):
//  - The constructor reads NOTIFY_SOCKET once; enabled() tells whether it was
//    set. When it is not, every call is a no-op that counts nothing, so the
//    same daemon code runs from a shell, a test or systemd.
//  - ready(), status(), stopping() and watchdog_ping() each send exactly one
//    datagram ("READY=1", "STATUS=<text>", "STOPPING=1", "WATCHDOG=1") through
//    libsystemd's sd_notify(). They never throw and never block beyond that
//    one send (a local datagram to PID 1, which drains its queue promptly).
//    A failed send increments error_count() and keeps the errno in
//    last_errno(); the daemon carries on, because losing a status line must
//    not stop the robot's map (a lost READY or the missing pings are what
//    systemd itself acts on).
//  - status() text is cut to kMaxStatusBytes and newlines become spaces (a
//    newline would start a new notify assignment). It copies into a buffer
//    sized once in the constructor: no allocation after construction.
//  - watchdog_interval() is systemd's WatchdogSec= for this process
//    (WATCHDOG_USEC, honoured only when WATCHDOG_PID is unset or our pid), or
//    nullopt when the watchdog is off.
//  - Not thread-safe: one thread (the daemon's main loop) owns it.
//
// Why the watchdog is fed from progress, not from a timer: WATCHDOG=1 must
// mean "every pipeline thread is alive and going round its loop". The daemon
// calls watchdog_ping() only when each stage thread has advanced its
// heartbeat since the previous ping (each does at least every 100 ms, with or
// without frames), gated by WatchdogGate at half the interval. A timer thread
// would keep pinging while a thread is stuck (a driver call that never
// returns, a deadlock), hiding exactly the failure the watchdog exists for.
// A camera that is merely gone is not such a failure: a restart would not
// bring it back, so the daemon keeps pinging, reconnects by itself and flags
// the map input_stale instead.
//
// Contract (WatchdogGate): pure rate limiter with no clock inside (the caller
// passes its own steady-clock time, which keeps it testable and free of
// system calls). should_ping(now) is true for the first call and then
// whenever at least interval/2 has passed since the last time it returned
// true; a true answer records now as the last ping. A time earlier than the
// last ping answers false. An interval <= 0 (watchdog off) never pings.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace travd::service {

class ServiceNotifier {
 public:
  static constexpr std::size_t kMaxStatusBytes = 256;

  ServiceNotifier();

  [[nodiscard]] bool enabled() const { return enabled_; }

  void ready();
  void status(std::string_view text);
  void stopping();
  void watchdog_ping();

  [[nodiscard]] std::optional<std::chrono::microseconds> watchdog_interval() const;

  [[nodiscard]] std::uint64_t sent_count() const { return sent_count_; }
  [[nodiscard]] std::uint64_t error_count() const { return error_count_; }
  // errno of the most recent failure, 0 if none yet.
  [[nodiscard]] int last_errno() const { return last_errno_; }

 private:
  void send(const char* message);

  bool enabled_ = false;
  std::string status_message_;
  std::uint64_t sent_count_ = 0;
  std::uint64_t error_count_ = 0;
  int last_errno_ = 0;
};

class WatchdogGate {
 public:
  using Clock = std::chrono::steady_clock;

  explicit WatchdogGate(std::chrono::microseconds interval);

  [[nodiscard]] bool should_ping(Clock::time_point now);

  [[nodiscard]] std::chrono::microseconds ping_period() const { return ping_period_; }

 private:
  bool enabled_;
  std::chrono::microseconds ping_period_;
  std::optional<Clock::time_point> last_ping_;
};

}  // namespace travd::service
