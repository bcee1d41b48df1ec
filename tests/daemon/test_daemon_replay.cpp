// The whole daemon on a replayed simulated sequence (gravity and pose from
// the recording): systemd notifications, the shared-memory map read by a
// separate C process, the UDP stream, the status socket, SIGTERM, the end of
// the input, and start-up errors. The daemon is the real travd binary; the
// test only plays the world around it (see daemon_harness.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

constexpr int kWindowCells = 120;
constexpr long kWatchdogUsec = 1'000'000;  // pings expected every 0.5..1 s

// Reads the raw copy the probe dumped for one map_sequence.
std::vector<std::uint64_t> read_dump(const std::string& path) {
  const std::string bytes = read_text_file(path);
  std::vector<std::uint64_t> copy((bytes.size() + 7) / 8);
  std::memcpy(copy.data(), bytes.data(), bytes.size());
  return copy;
}

const nlohmann::json& member(const nlohmann::json& object, const char* key) {
  static const nlohmann::json null_value;
  if (!object.is_object() || !object.contains(key)) return null_value;
  return object.at(key);
}

// A stage or latency summary: counts and ordered percentiles.
void check_timing_summary(const nlohmann::json& summary, const std::string& what) {
  INFO(what << " = " << summary.dump());
  REQUIRE(summary.is_object());
  for (const char* key : {"count", "p50_ms", "p99_ms", "max_ms"}) {
    INFO("key " << key);
    REQUIRE(member(summary, key).is_number());
  }
  CHECK(summary.at("count").get<double>() > 0);
  CHECK(summary.at("p50_ms").get<double>() >= 0.0);
  CHECK(summary.at("p50_ms").get<double>() <= summary.at("p99_ms").get<double>());
  CHECK(summary.at("p99_ms").get<double>() <= summary.at("max_ms").get<double>() + 1e-9);
}

}  // namespace

TEST_CASE("travd run on a replay: ready after the first map, shm and UDP agree, status answers, SIGTERM is clean",
          "[daemon]") {
  const std::string test = "replay";
  LabDaemonSetup setup(60);
  auto& [scratch, sequence, shm, notify, config] = setup;
  UdpMapSink udp;
  config.loop = true;  // frames keep flowing for as long as the checks take
  config.window_cells = kWindowCells;
  config.udp_enabled = true;
  config.udp_port = udp.port();
  const std::string config_path = write_daemon_config(scratch, config);

  const std::string probe_dir = scratch.file("probe");
  std::filesystem::create_directory(probe_dir);

  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, kWatchdogUsec),
                      scratch.file("travd.out"), scratch.file("travd.err"));
  // The controller starts with the daemon and waits for the segment.
  ChildProcess probe({kShmProbeBinary, shm.name(), probe_dir, "30", "100000"}, clean_environment(),
                     scratch.file("probe.out"), scratch.file("probe.err"));
  // Declared after the scratch dir, so it runs before the files are removed.
  PrintFilesAtExit logs({scratch.file("travd.err"), scratch.file("travd.out"), scratch.file("probe.err")});

  // --- READY=1 only once a map is in shared memory.
  const auto ready_at = wait_for_ready(notify, daemon, 20s);
  {
    INFO("daemon running: " << daemon.running());
    REQUIRE(ready_at.has_value());
  }
  const double time_to_ready_s = seconds_between(daemon.started(), *ready_at);
  report_figure(test, "time to READY=1 " + std::to_string(time_to_ready_s) + " s");
  CHECK(notify.segment_readable_at_ready());
  REQUIRE(notify.map_sequence_at_ready().has_value());
  CHECK(*notify.map_sequence_at_ready() >= 1u);
  CHECK(notify.lines_starting("READY=1").size() == 1);
  for (const auto& line : notify.lines_starting("READY=1")) {
    REQUIRE(line.sender_pid.has_value());
    CHECK(*line.sender_pid == daemon.pid());
  }
  // "First map published" means on every output: the kernel queued a whole
  // UDP map for the receiver before it queued READY=1 (kernel timestamps, so
  // how late the test's threads read them does not matter).
  const auto first_udp_map_ns = udp.first_map_kernel_ns();
  REQUIRE(first_udp_map_ns.has_value());
  const auto ready_lines = notify.lines_starting("READY=1");
  REQUIRE(!ready_lines.empty());
  REQUIRE(*first_udp_map_ns > 0);
  REQUIRE(ready_lines.front().kernel_ns > 0);
  CHECK(*first_udp_map_ns <= ready_lines.front().kernel_ns);
  report_figure(test, "first UDP map " + std::to_string(static_cast<double>(ready_lines.front().kernel_ns -
                                                                            *first_udp_map_ns) * 1e-6) +
                          " ms before READY=1");

  // --- Let frames flow; the watchdog must be fed meanwhile.
  const auto observe_from = Clock::now();
  std::this_thread::sleep_for(3500ms);
  REQUIRE(daemon.running());
  const auto observe_to = Clock::now();

  std::vector<Clock::time_point> pings;
  for (const auto& line : notify.lines_starting("WATCHDOG=1")) {
    if (line.at >= observe_from && line.at <= observe_to) pings.push_back(line.at);
  }
  report_figure(test, std::to_string(pings.size()) + " WATCHDOG=1 in " +
                          std::to_string(seconds_between(observe_from, observe_to)) + " s of streaming");
  REQUIRE(pings.size() >= 4);
  double min_gap_s = 1e9, max_gap_s = 0.0;
  for (std::size_t i = 1; i < pings.size(); ++i) {
    const double gap_s = seconds_between(pings[i - 1], pings[i]);
    min_gap_s = std::min(min_gap_s, gap_s);
    max_gap_s = std::max(max_gap_s, gap_s);
  }
  // No ping before READY=1: before the first map there is no progress to vouch for.
  for (const auto& ping : notify.lines_starting("WATCHDOG=1")) CHECK(ping.kernel_ns >= ready_lines.front().kernel_ns);
  report_figure(test, "watchdog ping gaps " + std::to_string(min_gap_s) + " .. " + std::to_string(max_gap_s) + " s");
  // Rate-limited to half the interval, and never late enough for systemd to fire.
  CHECK(min_gap_s >= 0.45 * static_cast<double>(kWatchdogUsec) / 1e6);
  CHECK(max_gap_s < static_cast<double>(kWatchdogUsec) / 1e6);
  const auto status_lines = notify.lines_starting("STATUS=");
  REQUIRE(!status_lines.empty());
  for (const auto& line : status_lines) CHECK(line.text.size() > std::string("STATUS=").size());
  report_figure(test, std::to_string(status_lines.size()) + " STATUS= lines, first \"" + status_lines.front().text +
                          "\", last \"" + status_lines.back().text + "\"");

  // --- The status socket.
  std::string error;
  const auto status = status_request(config.status_socket, R"({"cmd":"status"})", error);
  INFO("status request: " << error);
  REQUIRE(status.has_value());
  INFO("status document: " << status->dump());
  for (const char* key : {"uptime_s", "state", "degraded", "frames", "stages", "latency", "source", "gravity", "pose",
                          "map", "shm", "udp", "status_socket"}) {
    INFO("top-level key " << key);
    CHECK(status->contains(key));
  }
  CHECK(member(*status, "state") == "running");
  CHECK(member(*status, "uptime_s").is_number());
  const auto& degraded = member(*status, "degraded");
  CHECK(member(degraded, "bits").is_number_unsigned());
  CHECK(member(degraded, "reasons").is_array());
  const auto& frames = member(*status, "frames");
  for (const char* key : {"acquired", "processed", "published", "dropped", "rate_hz"}) {
    INFO("frames key " << key);
    REQUIRE(member(frames, key).is_number());
  }
  CHECK(frames.at("published").get<double>() > 0);
  CHECK(frames.at("published").get<double>() <= frames.at("acquired").get<double>());
  // Real-time pacing at the recording's 30 Hz (a "fast" replay would be far
  // above it, a stalled pipeline far below).
  const double rate_hz = frames.at("rate_hz").get<double>();
  report_figure(test, "status frames " + frames.dump());
  CHECK(rate_hz > 0.6 * kLabSequenceRateHz);
  CHECK(rate_hz < 1.4 * kLabSequenceRateHz);
  for (const char* stage : {"acquire", "normals", "label", "fuse"}) {
    const auto& summary = member(member(*status, "stages"), stage);
    check_timing_summary(summary, std::string("stages.") + stage);
    for (const char* key : {"dropped", "cpu_s"}) {
      INFO("stage " << stage << " key " << key);
      CHECK(member(summary, key).is_number());
    }
  }
  const auto& latency = member(member(*status, "latency"), "arrival_to_publish");
  check_timing_summary(latency, "latency.arrival_to_publish");
  if (latency.is_object() && latency.contains("p50_ms")) {
    report_figure(test, "arrival_to_publish " + latency.dump());
    report_figure(test, "stages " + member(*status, "stages").dump());
  }
  const auto& map = member(*status, "map");
  for (const char* key : {"map_sequence", "observed_cells", "traversable", "non_traversable", "unknown"}) {
    INFO("map key " << key);
    CHECK(member(map, key).is_number());
  }
  CHECK((member(map, "map_sequence").is_number() && map.at("map_sequence").get<double>() >= 1));
  CHECK(member(member(*status, "shm"), "name") == shm.name());
  CHECK(member(member(*status, "shm"), "map_sequence").is_number());
  const auto& udp_status = member(*status, "udp");
  for (const char* key : {"updates_offered", "updates_decimated", "updates_sent", "updates_dropped", "datagrams_sent",
                          "errors_would_block", "errors_refused", "errors_no_buffer", "errors_unreachable",
                          "errors_other", "last_errno"}) {
    INFO("udp key " << key);
    CHECK(member(udp_status, key).is_number());
  }
  CHECK((member(udp_status, "updates_sent").is_number() && udp_status.at("updates_sent").get<double>() > 0));
  CHECK(member(member(*status, "status_socket"), "requests").is_number());

  const auto snapshot = status_request(config.status_socket, R"({"cmd":"snapshot"})", error);
  INFO("snapshot request: " << error);
  REQUIRE(snapshot.has_value());
  REQUIRE(member(*snapshot, "width").is_number_integer());
  REQUIRE(member(*snapshot, "height").is_number_integer());
  REQUIRE(member(*snapshot, "cells").is_string());
  const auto cells = base64_decode(snapshot->at("cells").get<std::string>());
  REQUIRE(cells.has_value());
  const auto width = snapshot->at("width").get<std::size_t>();
  const auto height = snapshot->at("height").get<std::size_t>();
  CHECK(width > 0);
  CHECK(cells->size() == width * height);
  std::size_t snapshot_counts[4] = {0, 0, 0, 0};
  bool states_valid = true;
  for (const auto state : *cells) {
    if (state > 3) states_valid = false;
    else ++snapshot_counts[state];
  }
  CHECK(states_valid);
  CHECK(snapshot_counts[2] > 0);  // traversable floor
  CHECK(snapshot_counts[3] > 0);  // steps
  // What the picture draws over the cells: the robot inside the window, the
  // path it drove (the replay moves), the degraded reasons of the map.
  const nlohmann::json& robot = member(*snapshot, "robot");
  REQUIRE(member(robot, "x_m").is_number());
  REQUIRE(member(robot, "heading_rad").is_number());
  const double cell_m = member(*snapshot, "cell_m").get<double>();
  const double robot_column = (robot.at("x_m").get<double>() - member(*snapshot, "origin_x_m").get<double>()) / cell_m;
  CHECK(robot_column > 0.0);
  CHECK(robot_column < static_cast<double>(width));
  CHECK(member(*snapshot, "path_m").is_array());
  CHECK(member(*snapshot, "path_m").size() >= 2);
  CHECK(member(*snapshot, "degraded").is_array());

  const auto config_reply = status_request(config.status_socket, R"({"cmd":"config"})", error);
  INFO("config request: " << error);
  REQUIRE(config_reply.has_value());
  REQUIRE(member(*config_reply, "config").is_string());
  // The effective config is TOML the daemon itself would accept, holding
  // what this test configured.
  const auto effective = config_reply->at("config").get<std::string>();
  travd::TravdConfig served;
  REQUIRE_NOTHROW(served = travd::parse_config(effective, "status socket config"));
  CHECK(served.shm.name == shm.name());
  CHECK(served.shm.width_cells == kWindowCells);
  CHECK(served.replay.sequence_dir == sequence);
  CHECK(served.replay.loop);
  CHECK(served.udp.enabled);
  CHECK(served.udp.port == udp.port());
  CHECK(served.status.socket_path == config.status_socket);
  CHECK(served.pose.source == travd::pose::PoseSourceKind::kReplay);

  // --- SIGTERM: STOPPING=1, exit 0 within a second, the segment left consistent.
  const auto sigterm_at = stop_cleanly(daemon, SIGTERM, "SIGTERM", test);
  const auto stopping_at = notify.wait_for_line("STOPPING=1", 200ms);
  REQUIRE(stopping_at.has_value());
  report_figure(test, "STOPPING=1 " + std::to_string(seconds_between(sigterm_at, *stopping_at)) + " s after SIGTERM");
  CHECK(*stopping_at >= sigterm_at);
  CHECK(*stopping_at <= *daemon.exited_at());
  // The name is gone (controllers reopen it), and so is the status socket.
  const int reopened = ::shm_open(shm.name().c_str(), O_RDONLY, 0);
  const int reopen_errno = errno;
  if (reopened >= 0) ::close(reopened);
  CHECK(reopened < 0);
  CHECK(reopen_errno == ENOENT);
  CHECK(!std::filesystem::exists(config.status_socket));

  // --- The separate reader process.
  const auto probe_status = probe.wait_for(5000ms);
  INFO("probe stderr: " << read_text_file(scratch.file("probe.err")));
  REQUIRE(probe_status.has_value());
  CHECK(exit_code(*probe_status) == 0);
  auto report = read_key_values(probe_dir + "/report.txt");
  auto value = [&](const char* key) { return std::stod(report.count(key) ? report[key] : std::string("-1")); };
  std::string report_text = read_text_file(probe_dir + "/report.txt");
  INFO("probe report:\n" << report_text);
  report_figure(test, "shm reader: " + std::to_string(static_cast<long>(value("accepted"))) + " consistent copies, " +
                          std::to_string(static_cast<long>(value("retries"))) + " retries, " +
                          std::to_string(static_cast<long>(value("distinct"))) + " distinct maps " +
                          std::to_string(static_cast<long>(value("first_map_sequence"))) + ".." +
                          std::to_string(static_cast<long>(value("last_map_sequence"))));
  CHECK(value("accepted") >= 100);
  CHECK(value("torn_counts") == 0);
  CHECK(value("torn_repeat") == 0);
  CHECK(value("bad_cells") == 0);
  CHECK(value("nonmonotonic") == 0);
  CHECK(value("write_errors") == 0);
  CHECK(value("distinct") >= 30);
  CHECK(value("last_map_sequence") > value("first_map_sequence"));
  CHECK(value("width") == kWindowCells);
  CHECK(value("height") == kWindowCells);
  CHECK(value("writer_pid") == daemon.pid());
  CHECK(value("max_traversable") > 0);
  CHECK(value("max_non_traversable") > 0);
  CHECK(value("saw_writer_stopped") == 1);
  CHECK(value("have_final") == 1);
  const auto final_word = static_cast<std::uint32_t>(value("final_sequence_word"));
  const auto final_bits = static_cast<std::uint32_t>(value("final_degraded_bits"));
  CHECK((final_word & 1u) == 0u);
  CHECK((final_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u);
  CHECK(value("final_map_sequence") == value("last_map_sequence"));

  // --- UDP against shm: the same update carries the same window.
  const auto udp_maps = udp.maps();
  const auto udp_counters = udp.counters();
  report_figure(test, "UDP: " + std::to_string(udp_maps.size()) + " complete maps, " +
                          std::to_string(udp_counters.datagrams) + " datagrams, " +
                          std::to_string(udp_counters.rejected()) + " rejected, " +
                          std::to_string(udp_counters.incomplete_dropped) + " incomplete");
  CHECK(udp_maps.size() >= 30);
  CHECK(udp_counters.rejected() == 0);
  std::size_t compared = 0, cell_mismatches = 0, origin_mismatches = 0, header_mismatches = 0;
  std::size_t shm_maps_checked = 0, placement_mismatches = 0;
  for (const auto& entry : std::filesystem::directory_iterator(probe_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("shm-", 0) != 0) continue;
    const auto copy = read_dump(entry.path().string());
    const auto* header = reinterpret_cast<const travd_shm_header*>(copy.data());
    // Robot-centred: column 0 is the map cell floor(robot / cell) - width / 2.
    const auto expected_ix = static_cast<std::int64_t>(std::floor(header->robot_x_m / header->cell_m)) -
                             static_cast<std::int64_t>(header->width_cells / 2);
    const auto expected_iy = static_cast<std::int64_t>(std::floor(header->robot_y_m / header->cell_m)) -
                             static_cast<std::int64_t>(header->height_cells / 2);
    ++shm_maps_checked;
    if (header->origin_ix != expected_ix || header->origin_iy != expected_iy) ++placement_mismatches;
    const auto found = udp_maps.find(header->map_sequence);
    if (found == udp_maps.end()) continue;
    const auto& received = found->second;
    ++compared;
    const auto cell_mm = static_cast<std::int32_t>(std::lround(header->cell_m * 1000.0));
    if (received.width_cells != header->width_cells || received.height_cells != header->height_cells ||
        received.cell_size_mm != cell_mm) {
      ++header_mismatches;
      continue;
    }
    if (received.origin_x_mm != header->origin_ix * cell_mm || received.origin_y_mm != header->origin_iy * cell_mm) {
      ++origin_mismatches;
    }
    if (received.capture_timestamp_ns != header->capture_time_ns) ++header_mismatches;
    for (std::uint32_t row = 0; row < header->height_cells; ++row) {
      for (std::uint32_t column = 0; column < header->width_cells; ++column) {
        const travd_shm_cell shm_cell = travd_shm_cell_at(copy.data(), column, row);
        const auto& udp_cell = received.at(static_cast<int>(column), static_cast<int>(row));
        if (static_cast<std::uint8_t>(udp_cell.state) != shm_cell.state ||
            udp_cell.p_non_traversable_255 != shm_cell.p_non_traversable || udp_cell.height_mm != shm_cell.height_mm) {
          ++cell_mismatches;
        }
      }
    }
  }
  report_figure(test, std::to_string(compared) + " maps compared shm vs UDP: " + std::to_string(cell_mismatches) +
                          " cell, " + std::to_string(origin_mismatches) + " origin, " +
                          std::to_string(header_mismatches) + " header mismatches");
  report_figure(test, std::to_string(shm_maps_checked) + " shm windows checked for robot-centred placement: " +
                          std::to_string(placement_mismatches) + " misplaced");
  CHECK(shm_maps_checked >= 30);
  CHECK(placement_mismatches == 0);
  CHECK(compared >= 20);
  CHECK(cell_mismatches == 0);
  CHECK(origin_mismatches == 0);
  CHECK(header_mismatches == 0);
}

// At the end of its input the daemon stays up: it keeps serving the last map,
// republished with TRAVD_SHM_DEGRADED_INPUT_STALE so a controller sees the
// reason at once, and keeps feeding the watchdog because its threads still
// make progress (the daemon's design: restarting it would not bring frames
// back; see src/app/run_command.cpp).
TEST_CASE("travd run at the end of a replay without loop: the last map stays, flagged input_stale", "[daemon]") {
  const std::string test = "replay-end";
  constexpr int kFrames = 45;  // 1.5 s of frames
  LabDaemonSetup setup(kFrames);
  auto& [scratch, sequence, shm, notify, config] = setup;
  config.loop = false;
  config.window_cells = kWindowCells;
  const std::string config_path = write_daemon_config(scratch, config);

  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, kWatchdogUsec),
                      scratch.file("travd.out"), scratch.file("travd.err"));
  PrintFilesAtExit logs({scratch.file("travd.err"), scratch.file("travd.out")});
  REQUIRE(wait_for_ready(notify, daemon, 20s).has_value());

  // 1.5 s without a new capture = three watchdog half-periods, five input_stale_s.
  const InputEndObservation seen = follow_until_input_ends(shm.name(), daemon, 1.5, 20s);
  // A daemon is not a batch job: at the end of its input it stays up.
  REQUIRE(daemon.running());
  REQUIRE(seen.ended);
  report_figure(test, std::to_string(seen.distinct_captures) + " frames published of " + std::to_string(kFrames) +
                          "; last new frame at map_sequence " + std::to_string(seen.map_sequence_at_last_capture));
  CHECK(seen.distinct_captures >= 10);
  CHECK(seen.distinct_captures <= static_cast<std::size_t>(kFrames));
  const travd_shm_header* last_frame = header_of(seen.last_capture_copy);
  const travd_shm_header* latest = header_of(seen.latest_copy);
  REQUIRE(last_frame != nullptr);
  REQUIRE(latest != nullptr);
  report_figure(test, "after the end: map_sequence " + std::to_string(latest->map_sequence) + ", degraded bits " +
                          std::to_string(latest->degraded_bits));
  CHECK((latest->degraded_bits & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0u);
  CHECK(latest->capture_time_ns == last_frame->capture_time_ns);
  CHECK(latest->publish_time_ns > last_frame->publish_time_ns);  // the daemon is alive
  CHECK(same_window_and_cells(seen.last_capture_copy, seen.latest_copy));

  std::size_t pings_after_end = 0;
  for (const auto& ping : notify.lines_starting("WATCHDOG=1")) {
    if (ping.at > seen.last_new_capture_at + 200ms) ++pings_after_end;
  }
  report_figure(test, std::to_string(pings_after_end) + " WATCHDOG=1 in the 1.3 s after the last frame");
  CHECK(pings_after_end >= 1);

  std::string error;
  const auto status = status_request(config.status_socket, R"({"cmd":"status"})", error);
  INFO("status request: " << error);
  REQUIRE(status.has_value());
  INFO("status document: " << status->dump());
  report_figure(test,
                "degraded " + member(*status, "degraded").dump() + ", source " + member(*status, "source").dump());
  const auto& reasons = member(member(*status, "degraded"), "reasons");
  REQUIRE(reasons.is_array());
  CHECK(std::find(reasons.begin(), reasons.end(), nlohmann::json("input_stale")) != reasons.end());
  CHECK(member(*status, "state") == "running");
  const auto& frames = member(*status, "frames");
  REQUIRE(member(frames, "acquired").is_number());
  CHECK(frames.at("acquired").get<double>() == kFrames);

  // SIGINT (Ctrl-C in a shell) stops it as cleanly as SIGTERM; a mapping
  // held across the stop shows the final map, consistent and marked stopped.
  ShmView held(shm.name());
  REQUIRE(held.valid());
  (void)stop_cleanly(daemon, SIGINT, "SIGINT", test);
  CHECK(notify.wait_for_line("STOPPING=1", 200ms).has_value());
  CHECK((held.live_sequence_word() & 1u) == 0u);
  CHECK((held.live_degraded_bits() & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u);
  const travd_shm_header* final_map = held.read(10);
  REQUIRE(final_map != nullptr);
  CHECK(final_map->capture_time_ns == last_frame->capture_time_ns);
}

namespace {

// Runs the daemon on a config that must fail at start-up: its exit code and stderr.
std::pair<int, std::string> run_failing_start(ScratchDir& scratch, NotifySink& notify, const std::string& config_path) {
  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, kWatchdogUsec), scratch.file("travd.out"),
                      scratch.file("travd.err"));
  const auto status = daemon.wait_for(10000ms);
  REQUIRE(status.has_value());
  return {exit_code(*status), read_text_file(scratch.file("travd.err"))};
}

bool shm_segment_exists(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
  if (fd >= 0) ::close(fd);
  return fd >= 0;
}

}  // namespace

TEST_CASE("travd run start-up errors: exit 2 naming the file and line or the path, no READY, no segment left",
          "[daemon]") {
  ScratchDir scratch;
  SECTION("an unknown key") {
    ShmNameGuard shm(unique_shm_name());
    NotifySink notify(shm.name());
    const std::string config_path = scratch.file("bad.toml");
    write_text_file(config_path, "[daemon]\nsource = \"replay\"\nno_such_key = 1\n");
    const auto [code, err] = run_failing_start(scratch, notify, config_path);
    INFO("stderr: " << err);
    CHECK(code == 2);
    CHECK(err.find(config_path + ":3") != std::string::npos);
    CHECK(err.find("no_such_key") != std::string::npos);
    CHECK(notify.lines_starting("READY=1").empty());
  }
  SECTION("a replay directory that does not exist") {
    ShmNameGuard shm(unique_shm_name());
    NotifySink notify(shm.name());
    DaemonTestConfig config;
    config.sequence_dir = scratch.file("no-such-sequence");
    config.shm_name = shm.name();
    config.status_socket = scratch.file("status.sock");
    const std::string config_path = scratch.file("travd.toml");
    write_text_file(config_path, config.to_toml());
    const auto [code, err] = run_failing_start(scratch, notify, config_path);
    INFO("stderr: " << err);
    CHECK(code == 2);
    CHECK(err.find(config.sequence_dir) != std::string::npos);
    CHECK(notify.lines_starting("READY=1").empty());
    // Nothing half-started stays behind.
    CHECK(!shm_segment_exists(shm.name()));
    CHECK(!std::filesystem::exists(config.status_socket));
  }
  SECTION("a status socket that cannot be bound") {
    ShmNameGuard shm(unique_shm_name());
    NotifySink notify(shm.name());
    const std::string sequence = scratch.file("seq");
    make_lab_sequence(scratch, sequence, 2);
    DaemonTestConfig config;
    config.sequence_dir = sequence;
    config.shm_name = shm.name();
    config.status_socket = scratch.file("no-such-dir/status.sock");
    const std::string config_path = scratch.file("travd.toml");
    write_text_file(config_path, config.to_toml());
    const auto [code, err] = run_failing_start(scratch, notify, config_path);
    INFO("stderr: " << err);
    CHECK(code == 2);
    CHECK(err.find(config.status_socket) != std::string::npos);
    CHECK(err.find("errno 2") != std::string::npos);  // ENOENT, named as the spec asks
    CHECK(notify.lines_starting("READY=1").empty());
    CHECK(!shm_segment_exists(shm.name()));
  }
  SECTION("a Kinect source whose fakenect dump does not exist") {
    ShmNameGuard shm(unique_shm_name());
    NotifySink notify(shm.name());
    DaemonTestConfig config;
    config.source = "kinect";
    config.gravity = "kinect";
    config.pose_source = "none";
    config.shm_name = shm.name();
    config.status_socket = scratch.file("status.sock");
    const std::string config_path = scratch.file("travd.toml");
    write_text_file(config_path, config.to_toml());
    const std::string dump = scratch.file("no-such-dump");
    ChildProcess daemon(daemon_argv(config_path),
                        daemon_environment(&notify, kWatchdogUsec,
                                           {std::string("LD_LIBRARY_PATH=") + kFakenectDir, "FAKENECT_PATH=" + dump}),
                        scratch.file("travd.out"), scratch.file("travd.err"));
    const auto status = daemon.wait_for(10000ms);
    REQUIRE(status.has_value());
    const std::string err = read_text_file(scratch.file("travd.err")) + read_text_file(scratch.file("travd.out"));
    INFO("output: " << err);
    // 2 and a message from the daemon, not fakenect's own exit(1).
    CHECK(exit_code(*status) == 2);
    CHECK(err.find(dump) != std::string::npos);
    CHECK(notify.lines_starting("READY=1").empty());
  }
}

// A stop request that comes while the daemon is still starting (here: as
// soon as its status socket exists, before or around the first map) is
// honoured as cleanly as one in steady state.
TEST_CASE("travd run stops cleanly on SIGTERM during start-up", "[daemon]") {
  const std::string test = "early-sigterm";
  LabDaemonSetup setup(10);
  auto& [scratch, sequence, shm, notify, config] = setup;
  const std::string config_path = write_daemon_config(scratch, config);

  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, kWatchdogUsec),
                      scratch.file("travd.out"), scratch.file("travd.err"));
  PrintFilesAtExit logs({scratch.file("travd.err"), scratch.file("travd.out")});
  REQUIRE(wait_until([&] { return std::filesystem::exists(config.status_socket) || !daemon.running(); }, 20000ms,
                     1ms));
  REQUIRE(daemon.running());
  const auto sigterm_at = Clock::now();
  daemon.send_signal(SIGTERM);
  const auto wait_status = daemon.wait_for(3000ms);
  REQUIRE(wait_status.has_value());
  const double exit_after_s = seconds_between(sigterm_at, *daemon.exited_at());
  report_figure(test, "exit " + std::to_string(exit_code(*wait_status)) + " in " + std::to_string(exit_after_s) +
                          " s; READY=1 " + (notify.lines_starting("READY=1").empty() ? "not sent" : "sent") +
                          " before the stop");
  CHECK(exit_code(*wait_status) == 0);
  CHECK(exit_after_s < 1.0);
  CHECK(notify.wait_for_line("STOPPING=1", 200ms).has_value());
  const int leftover = ::shm_open(shm.name().c_str(), O_RDONLY, 0);
  if (leftover >= 0) ::close(leftover);
  CHECK(leftover < 0);
  CHECK(!std::filesystem::exists(config.status_socket));
}
