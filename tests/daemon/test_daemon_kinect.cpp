// The whole daemon on its live Kinect path: libfreenect is Debian's fakenect
// shim playing a dump made from a simulated, standing camera; gravity comes
// from the Kinect's own accelerometer (records in the dump, in sensor axes
// that the config maps into the camera frame) and there is no pose source.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"
#include "daemon/fakenect_from_sim.hpp"
#include "kinect/fakenect_dump.hpp"
#include "kinect/kinect_calibration.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

const nlohmann::json& member(const nlohmann::json& object, const char* key) {
  static const nlohmann::json null_value;
  if (!object.is_object() || !object.contains(key)) return null_value;
  return object.at(key);
}

// Heights of the traversable cells of a shm copy, mm.
std::vector<int> traversable_heights_mm(const travd_shm_header* header) {
  std::vector<int> heights;
  for (std::uint32_t row = 0; row < header->height_cells; ++row) {
    for (std::uint32_t column = 0; column < header->width_cells; ++column) {
      const travd_shm_cell cell = travd_shm_cell_at(header, column, row);
      if (cell.state == TRAVD_SHM_STATE_TRAVERSABLE && cell.height_mm != TRAVD_SHM_HEIGHT_NONE) {
        heights.push_back(cell.height_mm);
      }
    }
  }
  return heights;
}

}  // namespace

TEST_CASE("travd run on fakenect: gravity from the Kinect accelerometer, maps in shm, Kinect state in the status",
          "[daemon][kinect]") {
  const std::string test = "fakenect";
  constexpr double kCameraHeightM = 0.55;  // the simulator's default camera height
  constexpr int kDepthFrames = 90;         // 3 s at 30 Hz: still playing when READY=1 comes, even on a loaded machine
  // The dump's accelerometer reads in a real Kinect's axes (-x, -y, z) and
  // the depth is rendered through the IR camera's default intrinsics: the
  // daemon runs on its default [kinect] config, as on a robot. A daemon that
  // ignored the axis mapping would see gravity pointing up.
  const travd::Intrinsics ir = travd::kinect::ir_intrinsics_default();
  const std::string intrinsics = std::to_string(ir.fx_px) + "," + std::to_string(ir.fy_px) + "," +
                                 std::to_string(ir.cx_px) + "," + std::to_string(ir.cy_px);

  ScratchDir scratch;
  const std::string sequence = scratch.file("seq");
  run_sim(scratch, sequence,
          {"--scene", "lab", "--width", "640", "--height", "480", "--frames", "15", "--speed-mps", "0",
           "--camera-height-m", std::to_string(kCameraHeightM), "--intrinsics", intrinsics});
  const std::string dump = scratch.file("dump");
  std::filesystem::create_directory(dump);
  FakenectDumpSpec spec;
  spec.depth_frames = kDepthFrames;
  const FakenectDumpSummary summary = write_fakenect_from_sequence(sequence, dump, spec);
  REQUIRE(summary.depth_records == kDepthFrames);
  REQUIRE(summary.valid_pixel_fraction > 0.5);
  // The daemon validates the dump the same way before fakenect could exit().
  REQUIRE(travd::kinect::validate_fakenect_dump(dump) == static_cast<std::size_t>(kDepthFrames));

  ShmNameGuard shm(unique_shm_name());
  NotifySink notify(shm.name());
  DaemonTestConfig config;
  config.source = "kinect";
  config.gravity = "kinect";
  config.pose_source = "none";
  // camera_z_m stays 0: the floor's expected height below does not then
  // depend on whether pose "none" applies the mount.
  config.shm_name = shm.name();
  config.window_cells = 200;
  config.status_socket = scratch.file("status.sock");
  const std::string config_path = scratch.file("travd.toml");
  write_text_file(config_path, config.to_toml());

  constexpr long kWatchdogUsec = 1'000'000;
  ChildProcess daemon(daemon_argv(config_path),
                      daemon_environment(&notify, kWatchdogUsec,
                                         {std::string("LD_LIBRARY_PATH=") + kFakenectDir, "FAKENECT_PATH=" + dump}),
                      scratch.file("travd.out"), scratch.file("travd.err"));
  PrintFilesAtExit logs({scratch.file("travd.err"), scratch.file("travd.out")});

  const auto ready_at = wait_for_ready(notify, daemon, 20s);
  REQUIRE(ready_at.has_value());
  report_figure(test, "time to READY=1 " + std::to_string(seconds_between(daemon.started(), *ready_at)) + " s");
  REQUIRE(notify.map_sequence_at_ready().has_value());
  CHECK(*notify.map_sequence_at_ready() >= 1u);

  // While the dump plays: the Kinect streams.
  std::string error;
  const auto streaming = status_request(config.status_socket, R"({"cmd":"status"})", error);
  INFO("status request: " << error);
  REQUIRE(streaming.has_value());
  INFO("status while streaming: " << streaming->dump());
  const auto& kinect = member(*streaming, "kinect");
  REQUIRE(kinect.is_object());
  report_figure(test, "kinect while streaming " + kinect.dump());
  report_figure(test, "gravity " + member(*streaming, "gravity").dump());
  CHECK(member(kinect, "state") == "streaming");
  CHECK(member(kinect, "frames_received").is_number());
  CHECK((member(kinect, "frames_received").is_number() && kinect.at("frames_received").get<double>() > 0));
  // Gravity comes from the Kinect and is fresh, so no frame lacks a pose.
  const auto& gravity = member(*streaming, "gravity");
  CHECK(member(gravity, "source") == "kinect");
  // The status shows the gravity in use and the attitude it implies: the
  // simulator's camera is pitched 20 deg down, not rolled.
  const auto& in_use = member(gravity, "in_use");
  CHECK(member(in_use, "from") == "kinect");
  CHECK(member(in_use, "verdict") == "plausible");
  CHECK(member(in_use, "used") == true);
  REQUIRE(member(in_use, "pitch_down_deg").is_number());
  CHECK(in_use.at("pitch_down_deg").get<double>() == Approx(20.0).margin(1.0));
  REQUIRE(member(in_use, "roll_deg").is_number());
  CHECK(std::abs(in_use.at("roll_deg").get<double>()) < 1.0);
  REQUIRE(member(in_use, "age_s").is_number());
  CHECK(in_use.at("age_s").get<double>() >= 0.0);
  CHECK(in_use.at("age_s").get<double>() < 5.0);
  REQUIRE(member(in_use, "gravity_cam_mps2").is_array());
  CHECK(in_use.at("gravity_cam_mps2").at(1).get<double>() > 8.0);
  CHECK(member(member(*streaming, "gravity"), "stale") == false);
  const auto& streaming_reasons = member(member(*streaming, "degraded"), "reasons");
  REQUIRE(streaming_reasons.is_array());
  CHECK(std::find(streaming_reasons.begin(), streaming_reasons.end(), nlohmann::json("pose_unreliable")) ==
        streaming_reasons.end());

  // Follow the map until the dump has ended (no new capture for 1.5 s).
  const InputEndObservation seen = follow_until_input_ends(shm.name(), daemon, 1.5, 20s);
  REQUIRE(daemon.running());
  REQUIRE(seen.ended);
  const travd_shm_header* last_frame = header_of(seen.last_capture_copy);
  REQUIRE(last_frame != nullptr);
  const std::uint32_t traversable = last_frame->count_traversable;
  const std::uint32_t non_traversable = last_frame->count_non_traversable;
  std::vector<int> floor_heights_mm = traversable_heights_mm(last_frame);
  report_figure(test, std::to_string(seen.distinct_captures) + " frames published of " + std::to_string(kDepthFrames) +
                          " in the dump; last map: " + std::to_string(traversable) + " traversable, " +
                          std::to_string(non_traversable) + " non-traversable cells");
  CHECK(seen.distinct_captures >= 10);
  CHECK(seen.distinct_captures <= static_cast<std::size_t>(kDepthFrames));
  // The floor in front of the camera is seen as floor, level and where it
  // is: with pose source "none" the map is the camera's own gravity-aligned
  // frame with the camera at the origin (src/pose/pose_source.hpp), so the
  // floor lies one camera height below z = 0. A wrong accelerometer mapping tips it by 90 degrees.
  CHECK(traversable > 1000);
  REQUIRE(floor_heights_mm.size() > 1000);
  std::nth_element(floor_heights_mm.begin(), floor_heights_mm.begin() + static_cast<long>(floor_heights_mm.size() / 2),
                   floor_heights_mm.end());
  const int median_floor_mm = floor_heights_mm[floor_heights_mm.size() / 2];
  report_figure(test, "median traversable height " + std::to_string(median_floor_mm) + " mm");
  CHECK(std::abs(median_floor_mm + static_cast<int>(std::lround(kCameraHeightM * 1000.0))) < 40);
  CHECK(non_traversable > 0);  // the lab's 15 cm step and walls ahead

  // After the dump: a lost Kinect, a stale map, no more watchdog pings.
  const bool lost = wait_until(
      [&] {
        std::string e;
        const auto s = status_request(config.status_socket, R"({"cmd":"status"})", e);
        return s && member(member(*s, "kinect"), "state") != "streaming";
      },
      5000ms, 100ms);
  const auto after = status_request(config.status_socket, R"({"cmd":"status"})", error);
  REQUIRE(after.has_value());
  INFO("status after the dump: " << after->dump());
  report_figure(test, "kinect after the dump " + member(*after, "kinect").dump());
  report_figure(test, "degraded after the dump " + member(*after, "degraded").dump());
  CHECK(lost);
  const auto& kinect_after = member(*after, "kinect");
  CHECK((member(kinect_after, "connection_losses").is_number() &&
         kinect_after.at("connection_losses").get<double>() >= 1));
  const auto& reasons = member(member(*after, "degraded"), "reasons");
  REQUIRE(reasons.is_array());
  CHECK(std::find(reasons.begin(), reasons.end(), nlohmann::json("input_stale")) != reasons.end());
  const travd_shm_header* latest = header_of(seen.latest_copy);
  REQUIRE(latest != nullptr);
  CHECK((latest->degraded_bits & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0u);
  // The daemon's design: a missing camera does not stop the watchdog (the
  // source reconnects by itself; a restart would not bring the camera back).
  std::size_t pings_after_end = 0;
  for (const auto& ping : notify.lines_starting("WATCHDOG=1")) {
    if (ping.at > seen.last_new_capture_at + 200ms) ++pings_after_end;
  }
  report_figure(test, std::to_string(pings_after_end) + " WATCHDOG=1 after the dump ended");
  CHECK(pings_after_end >= 1);

  ShmView held(shm.name());
  REQUIRE(held.valid());
  (void)stop_cleanly(daemon, SIGTERM, "SIGTERM", test);
  CHECK(notify.wait_for_line("STOPPING=1", 200ms).has_value());
  CHECK((held.live_sequence_word() & 1u) == 0u);
  CHECK((held.live_degraded_bits() & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u);
  CHECK(held.read(10) != nullptr);
}
