// Writer death, from the controller's side (issue 11, finding 4): the
// reference reader travd-shm-read --watch, which follows the liveness rule of
// include/travd/travd_shm.h, must call a map stale once its writer stops
// beating (SIGSTOP), say the writer is gone after kill -9, and reattach to
// the segment a restarted daemon creates under the same name.
//
// Deterministic on a loaded machine: every wait is for a line in the
// reader's output, bounded; the only time asserted is an upper bound on how
// late the reader noticed (the stated maximum age plus a margin for load).
#include <catch2/catch.hpp>

#include <chrono>
#include <string>

#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

inline const char* const kShmReadBinary = TRAVD_DTEST_SHM_READ;

// Waits until the file holds `what` after byte `from`; returns the offset
// just past it, or npos on timeout.
std::size_t wait_for_text(const std::string& path, const std::string& what, std::size_t from,
                          std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const std::string text = read_text_file(path);
    if (text.size() > from) {
      const std::size_t at = text.find(what, from);
      if (at != std::string::npos) return at + what.size();
    }
    if (Clock::now() >= deadline) return std::string::npos;
    std::this_thread::sleep_for(5ms);
  }
}

}  // namespace

TEST_CASE("travd-shm-read: a stopped or killed writer's map is stale, a restarted one is reattached", "[daemon]") {
  const std::string test = "liveness";
  ScratchDir scratch;
  const std::string sequence = scratch.file("seq");
  make_lab_sequence(scratch, sequence, 20);
  ShmNameGuard shm(unique_shm_name());
  DaemonTestConfig config;
  config.sequence_dir = sequence;
  config.loop = true;
  config.shm_name = shm.name();
  config.status_socket = scratch.file("status_a.sock");
  const std::string config_a = scratch.file("travd_a.toml");
  write_text_file(config_a, config.to_toml());
  config.status_socket = scratch.file("status_b.sock");  // A's socket file outlives kill -9
  const std::string config_b = scratch.file("travd_b.toml");
  write_text_file(config_b, config.to_toml());

  NotifySink notify_a(shm.name());
  ChildProcess daemon_a(daemon_argv(config_a), daemon_environment(&notify_a, 0), scratch.file("a.out"),
                        scratch.file("a.err"));
  PrintFilesAtExit logs({scratch.file("a.err"), scratch.file("b.err"), scratch.file("reader.err")});
  REQUIRE(wait_for_ready(notify_a, daemon_a, 60000ms).has_value());

  const std::string reader_out = scratch.file("reader.out");
  ChildProcess reader({kShmReadBinary, shm.name(), "--watch", "--interval-ms", "20"}, clean_environment(), reader_out,
                      scratch.file("reader.err"));
  const std::string writer_a = "writer " + std::to_string(daemon_a.pid()) + "  ";
  std::size_t at = wait_for_text(reader_out, writer_a + "live", 0, 30000ms);
  REQUIRE(at != std::string::npos);

  // A writer that no longer runs (SIGSTOP: its pid still exists) is stale
  // by the heartbeat alone, within the stated maximum age.
  const auto stopped_at = Clock::now();
  daemon_a.send_signal(SIGSTOP);
  at = wait_for_text(reader_out, writer_a + "STALE", at, 30000ms);
  REQUIRE(at != std::string::npos);
  const double noticed_s = seconds_between(stopped_at, Clock::now());
  report_figure(test, "SIGSTOP seen as STALE after " + std::to_string(noticed_s) + " s (max age " +
                          std::to_string(TRAVD_SHM_LIVENESS_MAX_AGE_MS) + " ms)");
  CHECK(noticed_s < TRAVD_SHM_LIVENESS_MAX_AGE_MS * 1e-3 + 2.0);  // + reader interval and a loaded machine
  // Resumed, it beats again: live, without a reattach.
  daemon_a.send_signal(SIGCONT);
  at = wait_for_text(reader_out, writer_a + "live", at, 30000ms);
  REQUIRE(at != std::string::npos);

  // kill -9: no WRITER_STOPPED, the name stays linked; the pid hint says gone.
  daemon_a.send_signal(SIGKILL);
  REQUIRE(daemon_a.wait_for(5000ms).has_value());
  at = wait_for_text(reader_out, writer_a + "GONE", at, 30000ms);
  REQUIRE(at != std::string::npos);

  // A restarted daemon's new segment is found and followed.
  NotifySink notify_b(shm.name());
  ChildProcess daemon_b(daemon_argv(config_b), daemon_environment(&notify_b, 0), scratch.file("b.out"),
                        scratch.file("b.err"));
  REQUIRE(wait_for_ready(notify_b, daemon_b, 60000ms).has_value());
  at = wait_for_text(reader_out, "reattached", at, 30000ms);
  REQUIRE(at != std::string::npos);
  const std::string writer_b = "writer " + std::to_string(daemon_b.pid()) + "  live";
  REQUIRE(wait_for_text(reader_out, writer_b, at, 30000ms) != std::string::npos);
  (void)stop_cleanly(daemon_b, SIGTERM, "SIGTERM", test);
  // A clean stop is said at once (WRITER_STOPPED), not after the age.
  REQUIRE(wait_for_text(reader_out, "STOPPED", at, 30000ms) != std::string::npos);
  reader.send_signal(SIGTERM);
  REQUIRE(reader.wait_for(5000ms).has_value());
}
