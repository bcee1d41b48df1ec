// The daemon's signals, from outside (issue 11, finding 5): every signal
// someone may plausibly send ends in a clean stop or in a documented action,
// never in the default action that leaves the shm segment linked without
// WRITER_STOPPED and the socket file behind; and a SIGTERM while the daemon
// is still reading its config stops it as cleanly as one in steady state.
//
// Deterministic on a loaded machine: the tests wait for events (a log line,
// the signal leaving the process's pending set in /proc, the config FIFO
// being opened), never for a fixed time.
#include <sys/stat.h>

#include <catch2/catch.hpp>

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

constexpr long kWatchdogUsec = 1'000'000;

// The signals pending for the whole process (ShdPnd in /proc/PID/status:
// where kill() puts a signal that every thread blocks).
std::uint64_t shared_pending(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("ShdPnd:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
  }
  return 0;
}
bool is_pending(pid_t pid, int signal_number) {
  return (shared_pending(pid) >> (signal_number - 1) & 1u) != 0;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

bool shm_exists(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
  if (fd >= 0) ::close(fd);
  return fd >= 0;
}

}  // namespace

TEST_CASE("travd run: SIGUSR1 prints the status line, SIGUSR2 is ignored, SIGHUP stops cleanly", "[daemon]") {
  const std::string test = "signals";
  LabDaemonSetup setup(20);
  auto& [scratch, sequence, shm, notify, config] = setup;
  config.loop = true;
  const std::string config_path = write_daemon_config(scratch, config);
  const std::string err_path = scratch.file("travd.err");
  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, kWatchdogUsec), scratch.file("travd.out"),
                      err_path);
  PrintFilesAtExit logs({err_path});
  REQUIRE(wait_for_ready(notify, daemon, 60000ms).has_value());

  // SIGUSR1: one status line on stderr per signal, and the daemon serves on.
  daemon.send_signal(SIGUSR1);
  CHECK(wait_until([&] { return count_of(read_text_file(err_path), "travd: SIGUSR1: ") == 1; }, 10000ms));

  // SIGUSR2 (default action: exit by signal 12): taken and ignored, said once.
  for (int i = 0; i < 3; ++i) {
    daemon.send_signal(SIGUSR2);
    REQUIRE(wait_until([&] { return !is_pending(daemon.pid(), SIGUSR2) || !daemon.running(); }, 10000ms));
    REQUIRE(daemon.running());
  }
  CHECK(wait_until([&] { return count_of(read_text_file(err_path), "SIGUSR2 ignored") == 1; }, 10000ms));
  std::string error;
  INFO("status request: " << error);
  CHECK(status_request(config.status_socket, R"({"cmd":"status"})", error).has_value());
  daemon.send_signal(SIGUSR1);
  CHECK(wait_until([&] { return count_of(read_text_file(err_path), "travd: SIGUSR1: ") == 2; }, 10000ms));
  CHECK(count_of(read_text_file(err_path), "SIGUSR2 ignored") == 1);

  // SIGHUP (default action: exit by signal 1): the clean stop of SIGTERM,
  // saying that a new config takes a restart.
  ShmView held(shm.name());
  REQUIRE(held.valid());
  (void)stop_cleanly(daemon, SIGHUP, "SIGHUP", test);
  CHECK(notify.wait_for_line("STOPPING=1", 200ms).has_value());
  CHECK((held.live_degraded_bits() & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u);
  CHECK_FALSE(shm_exists(shm.name()));
  CHECK_FALSE(std::filesystem::exists(config.status_socket));
  const std::string err = read_text_file(err_path);
  CHECK(err.find("travd: SIGHUP: stopping (travd does not reload its config: restart it") != std::string::npos);
  CHECK(err.find("travd: stopped") != std::string::npos);
}

TEST_CASE("travd run: a SIGTERM while the config is still being read stops it cleanly, nothing opened",
          "[daemon]") {
  // The config is a FIFO: once the test's open for writing succeeds, travd is
  // inside main(), reading its config, before anything else has happened.
  // Without the signals blocked first thing in main() the SIGTERM kills it
  // there (exit by signal 15, what issue 11 saw in the first 5 ms).
  LabDaemonSetup setup(3);
  auto& [scratch, sequence, shm, notify, config] = setup;
  const std::string fifo = scratch.file("travd.toml");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::string err_path = scratch.file("travd.err");
  ChildProcess daemon(daemon_argv(fifo), daemon_environment(&notify, kWatchdogUsec), scratch.file("travd.out"),
                      err_path);
  PrintFilesAtExit logs({err_path});
  int writer = -1;
  REQUIRE(wait_until(
      [&] {
        writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);  // ENXIO until travd opens it to read
        return writer >= 0 || !daemon.running();
      },
      20000ms, 1ms));
  REQUIRE(writer >= 0);
  daemon.send_signal(SIGTERM);
  // Held pending (blocked), or the process is gone: either way decided now.
  REQUIRE(wait_until([&] { return is_pending(daemon.pid(), SIGTERM) || !daemon.running(); }, 10000ms, 1ms));
  const std::string text = config.to_toml();
  const int flags = ::fcntl(writer, F_GETFL);
  ::fcntl(writer, F_SETFL, flags & ~O_NONBLOCK);
  [[maybe_unused]] const ssize_t written = ::write(writer, text.data(), text.size());
  ::close(writer);
  const auto status = daemon.wait_for(10000ms);
  REQUIRE(status.has_value());
  INFO("wait status " << *status << (WIFSIGNALED(*status) ? " (killed by a signal)" : ""));
  CHECK(exit_code(*status) == 0);
  CHECK(notify.wait_for_line("STOPPING=1", 200ms).has_value());
  CHECK(notify.lines_starting("READY=1").empty());
  CHECK_FALSE(shm_exists(shm.name()));
  CHECK_FALSE(std::filesystem::exists(config.status_socket));
  CHECK(read_text_file(err_path).find("travd: SIGTERM: stopping") != std::string::npos);
}

TEST_CASE("the other subcommands still die by SIGTERM: only `travd run` takes signals itself", "[daemon]") {
  ScratchDir scratch;
  const std::string sequence = scratch.file("seq");
  make_lab_sequence(scratch, sequence, 3);
  const std::string fifo = scratch.file("replay.toml");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::string travd = daemon_argv("unused")[0];
  ChildProcess replay({travd, "replay", sequence, "--out", scratch.file("out"), "--config", fifo, "--quiet"},
                      clean_environment(), scratch.file("replay.out"), scratch.file("replay.err"));
  int writer = -1;
  REQUIRE(wait_until(
      [&] {
        writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
        return writer >= 0 || !replay.running();
      },
      20000ms, 1ms));
  REQUIRE(writer >= 0);
  replay.send_signal(SIGTERM);
  const auto status = replay.wait_for(10000ms);
  ::close(writer);
  REQUIRE(status.has_value());
  CHECK(WIFSIGNALED(*status));
  CHECK((WIFSIGNALED(*status) && WTERMSIG(*status) == SIGTERM));
}
