// `travd run`: the daemon's main thread. It owns signals, systemd
// notification and the daemon's housekeeping; the pipeline runs on the
// threads daemon::Daemon starts.
#include <signal.h>
#include <time.h>

#include <chrono>
#include <cstdio>

#include "app/commands.hpp"
#include "config/config.hpp"
#include "daemon/daemon.hpp"
#include "service/sd_notify.hpp"

namespace travd::app {
namespace {

using Clock = std::chrono::steady_clock;

// How often the main thread wakes for housekeeping when no signal comes.
constexpr long kHousekeepingPeriodNs = 100'000'000;
// STATUS= is sent at least this often, and whenever the degraded bits change.
constexpr auto kStatusPeriod = std::chrono::seconds(2);

}  // namespace

int run_daemon(const RunOptions& options) {
  // The same validation as `travd check-config` (config.hpp), before anything starts.
  const TravdConfig config = load_daemon_config(options.config_path);

  // Signals are taken synchronously by this thread (sigtimedwait), so no
  // handler runs inside a pipeline thread and nothing async-signal-unsafe can
  // happen. The mask is set before any thread starts; threads inherit it.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  // A controller that closes its end must not kill the daemon.
  signal(SIGPIPE, SIG_IGN);

  service::ServiceNotifier notifier;
  daemon::Daemon travd(config, to_toml(config));
  notifier.status("starting: opening sensors and outputs");
  travd.start();
  std::fprintf(stderr, "travd: started (source %s, gravity %s, pose %s); waiting for the first map\n",
               std::string(name_of(config.daemon.source)).c_str(), std::string(name_of(config.daemon.gravity)).c_str(),
               std::string(name_of(config.pose.source)).c_str());

  service::WatchdogGate watchdog(notifier.watchdog_interval().value_or(std::chrono::microseconds(0)));
  bool ready = false;
  bool progress_pending = false;
  std::uint32_t last_bits = 0;
  Clock::time_point last_status{};
  int signal_number = 0;
  while (true) {
    const timespec period{0, kHousekeepingPeriodNs};
    siginfo_t info{};
    signal_number = sigtimedwait(&stop_signals, &info, &period);
    if (signal_number == SIGTERM || signal_number == SIGINT) break;

    const daemon::HousekeepingResult result = travd.housekeeping();
    const Clock::time_point now = Clock::now();
    if (result.first_map_published && !ready) {
      ready = true;
      notifier.ready();
      std::fprintf(stderr, "travd: ready: first map published\n");
    }
    // WATCHDOG=1 only for real progress: every stage thread has gone round
    // its loop since the last ping. A stuck thread stops the pings and
    // systemd restarts the service; a missing camera does not (the daemon
    // reconnects by itself and says so in degraded_bits).
    progress_pending |= result.progress;
    if (ready && progress_pending && watchdog.should_ping(now)) {
      notifier.watchdog_ping();
      progress_pending = false;
    }
    if (now - last_status >= kStatusPeriod || result.degraded_bits != last_bits) {
      notifier.status(result.status_line);
      last_status = now;
      last_bits = result.degraded_bits;
    }
  }
  std::fprintf(stderr, "travd: %s: stopping\n", signal_number == SIGINT ? "SIGINT" : "SIGTERM");
  notifier.stopping();
  travd.stop();
  travd.housekeeping();  // print what the threads said on the way out
  std::fprintf(stderr, "travd: stopped\n");
  return 0;
}

}  // namespace travd::app
