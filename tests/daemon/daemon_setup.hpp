// Inputs of the whole-daemon tests: a simulated sequence from travd-sim, the
// daemon's TOML config, and the daemon process with systemd's environment.
//
// Contract:
//  - The binaries come from compile definitions set by tests/daemon/
//    CMakeLists.txt (TRAVD_DTEST_TRAVD, TRAVD_DTEST_SIM, TRAVD_DTEST_SHM_PROBE,
//    TRAVD_DTEST_FAKENECT_DIR), so the test always runs the travd of its own
//    build tree.
//  - run_sim() writes a sequence or fails the test (REQUIRE) with the
//    simulator's stderr.
//  - DaemonConfig's fields are the few keys the tests vary; to_toml() writes
//    only keys of the daemon spec (config/default.toml), everything else keeps
//    its default.
//  - wait_for_ready() stops waiting as soon as the daemon has exited.
//  - unique_shm_name() differs per process and call, so concurrent ctest runs
//    never share a segment.
#pragma once

#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "daemon/daemon_harness.hpp"

namespace travd::daemon_test {

inline const char* const kTravdBinary = TRAVD_DTEST_TRAVD;
inline const char* const kSimBinary = TRAVD_DTEST_SIM;
inline const char* const kShmProbeBinary = TRAVD_DTEST_SHM_PROBE;
inline const char* const kFakenectDir = TRAVD_DTEST_FAKENECT_DIR;

inline std::string unique_shm_name() {
  static std::atomic<int> counter{0};
  return "/travd_dtest_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
}

// Figures for the report: printed so `ctest -V` and the CI log show them.
inline void report_figure(const std::string& test, const std::string& text) {
  std::printf("[daemon figures] %s: %s\n", test.c_str(), text.c_str());
  std::fflush(stdout);
}

// travd-sim with the given extra arguments into out_dir.
inline void run_sim(const ScratchDir& scratch, const std::string& out_dir, const std::vector<std::string>& args) {
  std::vector<std::string> argv{kSimBinary, "--out", out_dir, "--no-ground-truth"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess sim(argv, clean_environment(), scratch.file("sim.out"), scratch.file("sim.err"));
  const auto status = sim.wait_for(std::chrono::seconds(60));
  INFO("travd-sim stderr: " << read_text_file(scratch.file("sim.err")));
  REQUIRE(status.has_value());
  REQUIRE(exit_code(*status) == 0);
}

// A lab sequence at 320x240, 30 Hz: cheap to render and to process on a
// loaded 2-core machine, and its first metres hold floor and steps.
inline constexpr double kLabSequenceRateHz = 30.0;
inline void make_lab_sequence(const ScratchDir& scratch, const std::string& dir, int frames) {
  run_sim(scratch, dir,
          {"--scene", "lab", "--width", "320", "--height", "240", "--frames", std::to_string(frames), "--rate-hz",
           std::to_string(kLabSequenceRateHz)});
}

struct DaemonTestConfig {
  std::string source = "replay";  // daemon.source
  std::string gravity = "replay";
  std::string pose_source = "replay";
  std::string sequence_dir;
  bool loop = false;
  std::string pacing = "realtime";
  std::string shm_name;
  int window_cells = 120;
  bool udp_enabled = false;
  std::uint16_t udp_port = 0;
  std::string status_socket;
  std::string accel_axes_in_camera;  // empty: the default (a real Kinect's axes)
  double camera_z_m = 0.0;
  std::uint16_t pose_udp_port = 0;  // [pose] udp_port; 0: the default
  double initial_backoff_s = 0.5;
  std::string extra;  // appended verbatim (more tables)

  [[nodiscard]] std::string to_toml() const {
    std::string t;
    t += "# written by test_daemon_whole\n";
    t += "[daemon]\n";
    t += "source = \"" + source + "\"\n";
    t += "gravity = \"" + gravity + "\"\n";
    t += "\n[replay]\n";
    t += "sequence_dir = \"" + sequence_dir + "\"\n";
    t += "pacing = \"" + pacing + "\"\n";
    t += std::string("loop = ") + (loop ? "true" : "false") + "\n";
    t += "\n[kinect]\n";
    if (!accel_axes_in_camera.empty()) t += "accel_axes_in_camera = \"" + accel_axes_in_camera + "\"\n";
    t += "initial_backoff_s = " + std::to_string(initial_backoff_s) + "\n";
    t += "\n[pose]\n";
    t += "source = \"" + pose_source + "\"\n";
    t += "camera_z_m = " + std::to_string(camera_z_m) + "\n";
    if (pose_udp_port != 0) t += "udp_port = " + std::to_string(pose_udp_port) + "\n";
    t += "\n[shm]\n";
    t += "name = \"" + shm_name + "\"\n";
    t += "width_cells = " + std::to_string(window_cells) + "\n";
    t += "height_cells = " + std::to_string(window_cells) + "\n";
    t += "\n[udp]\n";
    t += std::string("enabled = ") + (udp_enabled ? "true" : "false") + "\n";
    t += "host = \"127.0.0.1\"\n";
    t += "port = " + std::to_string(udp_enabled ? udp_port : 47200) + "\n";
    t += "width_cells = " + std::to_string(window_cells) + "\n";
    t += "height_cells = " + std::to_string(window_cells) + "\n";
    t += "\n[status]\n";
    t += "socket_path = \"" + status_socket + "\"\n";
    t += extra;
    return t;
  }
};

// What most whole-daemon tests start from: a scratch directory holding a lab
// sequence (make_lab_sequence), a shm segment of a unique name (unlinked
// before and after), systemd's notify socket, and a config naming the
// sequence, the segment and a status socket in the scratch directory. A test
// sets the keys it varies, then writes the config. Members in construction
// order, so `auto& [scratch, sequence, shm, notify, config] = setup;` names them.
struct LabDaemonSetup {
  explicit LabDaemonSetup(int frames) {
    make_lab_sequence(scratch, sequence, frames);
    config.sequence_dir = sequence;
    config.shm_name = shm.name();
    config.status_socket = scratch.file("status.sock");
  }
  ScratchDir scratch;
  std::string sequence = scratch.file("seq");
  ShmNameGuard shm{unique_shm_name()};
  NotifySink notify{shm.name()};
  DaemonTestConfig config;
};

// Writes config as scratch_dir/travd.toml; returns its path.
inline std::string write_daemon_config(const ScratchDir& scratch, const DaemonTestConfig& config) {
  const std::string path = scratch.file("travd.toml");
  write_text_file(path, config.to_toml());
  return path;
}

// `travd run --config config_path` with NOTIFY_SOCKET (and WATCHDOG_USEC when
// watchdog_usec > 0) set as systemd would, plus extra environment entries.
inline std::vector<std::string> daemon_environment(const NotifySink* notify, long watchdog_usec,
                                                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> env = clean_environment();
  if (notify != nullptr) env.push_back("NOTIFY_SOCKET=" + notify->address());
  if (watchdog_usec > 0) env.push_back("WATCHDOG_USEC=" + std::to_string(watchdog_usec));
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

// TRAVD_DTEST_TRAVD_BINARY in the environment runs the tests against another
// travd (an installed one); by default they run this build tree's.
inline std::vector<std::string> daemon_argv(const std::string& config_path) {
  const char* other = std::getenv("TRAVD_DTEST_TRAVD_BINARY");
  return {other != nullptr && *other != '\0' ? other : kTravdBinary, "run", "--config", config_path};
}

// READY=1's arrival time; gives up early when the daemon has exited.
inline std::optional<Clock::time_point> wait_for_ready(const NotifySink& notify, ChildProcess& daemon,
                                                       std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (auto at = notify.wait_for_line("READY=1", std::chrono::milliseconds(50))) return at;
    if (!daemon.running() || Clock::now() >= deadline) {
      return notify.wait_for_line("READY=1", std::chrono::milliseconds(0));
    }
  }
}

// Sends signal_number (SIGTERM / SIGINT) and checks the clean stop every
// daemon test expects: exit status 0 within a second. Returns when the signal
// was sent, for timing what follows.
inline Clock::time_point stop_cleanly(ChildProcess& daemon, int signal_number, const char* signal_name,
                                      const std::string& test) {
  const auto sent_at = Clock::now();
  daemon.send_signal(signal_number);
  const auto wait_status = daemon.wait_for(std::chrono::milliseconds(3000));
  REQUIRE(wait_status.has_value());
  const double exit_after_s = seconds_between(sent_at, *daemon.exited_at());
  report_figure(test, "exit " + std::to_string(exit_code(*wait_status)) + " after " + signal_name + " in " +
                          std::to_string(exit_after_s) + " s");
  CHECK(exit_code(*wait_status) == 0);
  CHECK(exit_after_s < 1.0);
  return sent_at;
}

// A daemon run that ends with its input: `travd run` on config (written to
// the scratch dir; config.shm_name and status_socket must be set) until no new
// capture appeared for 1.5 s, then its status document, then SIGTERM with the
// clean-stop checks. What the controller saw is in `seen`.
struct FinishedRun {
  InputEndObservation seen;
  nlohmann::json status;
  std::string config_path;
};

inline FinishedRun run_until_input_ends(const ScratchDir& scratch, const DaemonTestConfig& config,
                                        const std::string& test, std::chrono::milliseconds timeout,
                                        const std::vector<std::string>& environment = {}) {
  FinishedRun run;
  run.config_path = write_daemon_config(scratch, config);
  ChildProcess daemon(daemon_argv(run.config_path), daemon_environment(nullptr, 0, environment),
                      scratch.file("travd.out"), scratch.file("travd.err"));
  PrintFilesAtExit logs({scratch.file("travd.err")});
  run.seen = follow_until_input_ends(config.shm_name, daemon, 1.5, timeout);
  REQUIRE(daemon.running());
  REQUIRE(run.seen.ended);
  std::string error;
  const auto status = status_request(config.status_socket, R"({"cmd":"status"})", error);
  INFO("status request: " << error);
  REQUIRE(status.has_value());
  run.status = *status;
  (void)stop_cleanly(daemon, SIGTERM, "SIGTERM", test);
  return run;
}

}  // namespace travd::daemon_test
