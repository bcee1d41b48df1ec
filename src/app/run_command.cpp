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
#include "travd_version.h"

namespace travd::app {
namespace {

using Clock = std::chrono::steady_clock;

// How often the main thread wakes for housekeeping when no signal comes.
constexpr long kHousekeepingPeriodNs = 100'000'000;
// STATUS= is sent at least this often, and whenever the degraded bits change.
constexpr auto kStatusPeriod = std::chrono::seconds(2);

// Every signal whose default action would end the daemon without its clean
// stop (shm map marked WRITER_STOPPED and unlinked, status socket removed) and
// that someone may plausibly send: the terminal's hang-up, the user signals.
// SIGQUIT keeps its core dump, SIGKILL / SIGABRT (the watchdog) cannot be
// handled anyway.
sigset_t daemon_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  for (const int signal_number : {SIGTERM, SIGINT, SIGHUP, SIGUSR1, SIGUSR2}) sigaddset(&signals, signal_number);
  return signals;
}

bool is_stop_signal(int signal_number) {
  return signal_number == SIGTERM || signal_number == SIGINT || signal_number == SIGHUP;
}

const char* signal_name(int signal_number) {
  switch (signal_number) {
    case SIGTERM: return "SIGTERM";
    case SIGINT: return "SIGINT";
    case SIGHUP: return "SIGHUP";
    case SIGUSR1: return "SIGUSR1";
    case SIGUSR2: return "SIGUSR2";
    default: return "signal";
  }
}

void print_stopping(int signal_number) {
  // travd has no reload (a config change can resize every buffer the stage
  // threads own): whoever sends SIGHUP expecting one is told to restart.
  std::fprintf(stderr, "travd: %s: stopping%s\n", signal_name(signal_number),
               signal_number == SIGHUP ? " (travd does not reload its config: restart it to apply a new one)" : "");
}

}  // namespace

void block_daemon_signals() {
  const sigset_t signals = daemon_signals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
}

void unblock_daemon_signals() {
  const sigset_t signals = daemon_signals();
  pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
}

int run_daemon(const RunOptions& options) {
  // Signals are taken synchronously by this thread (sigtimedwait), so no
  // handler runs inside a pipeline thread and nothing async-signal-unsafe can
  // happen. main() has blocked them already (a signal in the first
  // milliseconds stays pending); blocking again keeps this function correct
  // on its own. The mask is set before any thread starts; threads inherit it.
  block_daemon_signals();
  const sigset_t signals = daemon_signals();
  // A controller that closes its end must not kill the daemon.
  signal(SIGPIPE, SIG_IGN);
  // The first line in the journal says which build is running.
  std::fprintf(stderr, "travd %s: run --config %s\n", TRAVD_VERSION_FULL, options.config_path.c_str());

  // The same validation as `travd check-config` (config.hpp), before anything starts.
  const TravdConfig config = load_daemon_config(options.config_path);

  service::ServiceNotifier notifier;
  // A stop asked for while the config loaded: nothing has been opened yet, so
  // there is nothing to start just to stop it again.
  {
    const timespec now{0, 0};
    siginfo_t info{};
    int pending = 0;
    while ((pending = sigtimedwait(&signals, &info, &now)) > 0 && !is_stop_signal(pending)) {
    }
    if (is_stop_signal(pending)) {
      print_stopping(pending);
      notifier.stopping();
      std::fprintf(stderr, "travd: stopped before start-up\n");
      return 0;
    }
  }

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
  bool usr2_logged = false;
  while (true) {
    const timespec period{0, kHousekeepingPeriodNs};
    siginfo_t info{};
    signal_number = sigtimedwait(&signals, &info, &period);
    if (is_stop_signal(signal_number)) break;
    if (signal_number == SIGUSR2 && !usr2_logged) {
      // Once: a loop sending it must not fill the journal.
      std::fprintf(stderr, "travd: SIGUSR2 ignored (no action is defined; SIGUSR1 prints the status line)\n");
      usr2_logged = true;
    }

    const daemon::HousekeepingResult result = travd.housekeeping();
    if (signal_number == SIGUSR1) std::fprintf(stderr, "travd: SIGUSR1: %s\n", result.status_line.c_str());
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
  print_stopping(signal_number);
  notifier.stopping();
  travd.stop();
  travd.housekeeping();  // print what the threads said on the way out
  std::fprintf(stderr, "travd: stopped\n");
  return 0;
}

}  // namespace travd::app
