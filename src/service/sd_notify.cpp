#include "service/sd_notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace travd::service {

namespace {
constexpr std::string_view kStatusPrefix = "STATUS=";
}

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && socket[0] != '\0';
  status_message_.reserve(kStatusPrefix.size() + kMaxStatusBytes + 1);
}

void ServiceNotifier::send(const char* message) {
  if (!enabled_) return;
  // unset_environment = 0: the variables must survive for later pings.
  const int result = sd_notify(0, message);
  if (result > 0) {
    ++sent_count_;
  } else if (result < 0) {
    ++error_count_;
    last_errno_ = -result;
  } else {
    // 0 means libsystemd found no NOTIFY_SOCKET although we saw one: somebody
    // unset it after construction. Count it so the loss is visible.
    ++error_count_;
    last_errno_ = 0;
  }
}

void ServiceNotifier::ready() { send("READY=1"); }

void ServiceNotifier::stopping() { send("STOPPING=1"); }

void ServiceNotifier::watchdog_ping() { send("WATCHDOG=1"); }

void ServiceNotifier::status(std::string_view text) {
  if (!enabled_) return;
  if (text.size() > kMaxStatusBytes) text = text.substr(0, kMaxStatusBytes);
  // Capacity was reserved for prefix + kMaxStatusBytes, so this never allocates.
  status_message_.assign(kStatusPrefix);
  for (const char c : text) status_message_.push_back(c == '\n' || c == '\0' ? ' ' : c);
  send(status_message_.c_str());
}

std::optional<std::chrono::microseconds> ServiceNotifier::watchdog_interval() const {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return std::nullopt;
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(usec));
}

WatchdogGate::WatchdogGate(std::chrono::microseconds interval)
    : enabled_(interval.count() > 0), ping_period_(enabled_ ? interval / 2 : std::chrono::microseconds(0)) {}

bool WatchdogGate::should_ping(Clock::time_point now) {
  if (!enabled_) return false;
  if (last_ping_ && (now < *last_ping_ || now - *last_ping_ < ping_period_)) return false;
  last_ping_ = now;
  return true;
}

}  // namespace travd::service
