// The whole daemon with travd's own depth odometry as its pose source
// (pose.source = "icp"): on a replay of a simulated turning drive, and on
// Debian's fakenect playing a standing Kinect. The odometry gets no pose from
// anywhere: it must place the frames itself.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"
#include "daemon/fakenect_from_sim.hpp"
#include "kinect/kinect_calibration.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

double number_at(const nlohmann::json& doc, std::initializer_list<const char*> path) {
  const nlohmann::json* node = &doc;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return std::nan("");
    node = &node->at(key);
  }
  return node->is_number() ? node->get<double>() : std::nan("");
}

// Median height (mm) of the traversable cells of a shm copy.
int median_traversable_height_mm(const travd_shm_header* header) {
  std::vector<int> heights;
  for (std::uint32_t row = 0; row < header->height_cells; ++row) {
    for (std::uint32_t column = 0; column < header->width_cells; ++column) {
      const travd_shm_cell cell = travd_shm_cell_at(header, column, row);
      if (cell.state == TRAVD_SHM_STATE_TRAVERSABLE && cell.height_mm != TRAVD_SHM_HEIGHT_NONE) {
        heights.push_back(cell.height_mm);
      }
    }
  }
  if (heights.empty()) return 100000;
  std::nth_element(heights.begin(), heights.begin() + static_cast<long>(heights.size() / 2), heights.end());
  return heights[heights.size() / 2];
}

}  // namespace

TEST_CASE("travd run with pose.source = icp on a replay: the odometry places a turning drive", "[daemon][icp]") {
  const std::string test = "icp-replay";
  constexpr double kCameraHeightM = 0.55;
  ScratchDir scratch;
  const std::string sequence_dir = scratch.file("seq");
  run_sim(scratch, sequence_dir,
          {"--scene", "lab", "--width", "640", "--height", "480", "--frames", "120", "--turn-deg-s", "6", "--seed",
           "11", "--camera-height-m", std::to_string(kCameraHeightM)});

  ShmNameGuard shm(unique_shm_name());
  DaemonTestConfig config;
  config.sequence_dir = sequence_dir;
  config.pacing = "fast";
  config.pose_source = "icp";
  config.camera_z_m = kCameraHeightM;
  config.shm_name = shm.name();
  config.window_cells = 200;
  config.status_socket = scratch.file("status.sock");
  const FinishedRun run = run_until_input_ends(scratch, config, test, 120s);
  const nlohmann::json& status = run.status;
  report_figure(test, "pose " + status["pose"].dump());

  const travd::TumSequence sequence = travd::TumSequence::open(sequence_dir);
  const auto& icp = status["pose"]["icp"];
  REQUIRE(icp.is_object());
  CHECK(icp["frames"] == sequence.size());
  CHECK(icp["lost"] == 0);
  CHECK(number_at(status, {"frames", "processed"}) == static_cast<double>(sequence.size()));

  // Where the odometry says the camera ended, against the truth: the drive's
  // length and the turn, in the odometry's own gravity-aligned frame (it
  // starts at the origin facing +x, the camera at the mount height).
  const travd::CameraToMap first = *sequence.frame(0).camera_to_world;
  const travd::CameraToMap last = *sequence.frame(sequence.size() - 1).camera_to_world;
  const double true_distance_m = (last.translation() - first.translation()).head<2>().norm();
  const auto& position = status["map"]["camera_position_m"];
  REQUIRE(position.is_array());
  const Eigen::Vector3d end(position[0].get<double>(), position[1].get<double>(), position[2].get<double>());
  const double distance_m = end.head<2>().norm();
  report_figure(test, "drive " + std::to_string(true_distance_m) + " m in truth, " + std::to_string(distance_m) +
                          " m by the odometry; camera height " + std::to_string(end.z()) + " m");
  CHECK(true_distance_m > 1.0);
  CHECK(std::abs(distance_m - true_distance_m) < 0.02 * true_distance_m);
  CHECK(std::abs(end.z() - kCameraHeightM) < 0.03);

  // The map is level and in place: the floor at z = 0, obstacles seen.
  const travd_shm_header* header = header_of(run.seen.latest_copy);
  REQUIRE(header != nullptr);
  report_figure(test, std::to_string(header->count_traversable) + " traversable, " +
                          std::to_string(header->count_non_traversable) + " non-traversable cells");
  // The map says how its pose was found: travd's depth odometry, good or
  // (a degenerate view) unreliable with the axes it could not observe.
  const std::uint32_t pose_state = header->pose_state;
  report_figure(test, std::string("pose_state ") + travd_pose_source_name(TRAVD_POSE_STATE_SOURCE(pose_state)) + "/" +
                          travd_pose_status_name(TRAVD_POSE_STATE_STATUS(pose_state)) + "/" +
                          travd_pose_reason_name(TRAVD_POSE_STATE_REASON(pose_state)));
  CHECK(TRAVD_POSE_STATE_SOURCE(pose_state) == TRAVD_POSE_SOURCE_ICP);
  if (TRAVD_POSE_STATE_STATUS(pose_state) == TRAVD_POSE_STATUS_UNRELIABLE) {
    CHECK(TRAVD_POSE_STATE_REASON(pose_state) == TRAVD_POSE_REASON_ICP_DEGENERATE);
    CHECK(TRAVD_POSE_STATE_WEAK_AXES(pose_state) != 0);
  } else {
    CHECK(TRAVD_POSE_STATE_STATUS(pose_state) == TRAVD_POSE_STATUS_GOOD);
    CHECK(TRAVD_POSE_STATE_REASON(pose_state) == TRAVD_POSE_REASON_NONE);
  }
  CHECK(header->count_traversable > 3000);
  CHECK(header->count_non_traversable > 100);
  CHECK(std::abs(median_traversable_height_mm(header)) < 30);
}

// A standing Kinect seeing mostly the lab's floor through the IR camera's
// intrinsics, the dump's ten frames looped: its one weakly observed direction
// hovers at the weak threshold. Before the weak directions had hysteresis
// (odometry_config.hpp, weak_rejoin_factor) the frames just above it moved the
// camera ~4 mm each and the weak frames held that: 0.5 m over 150 frames.
TEST_CASE("travd run with pose.source = icp on fakenect: a standing Kinect does not drift",
          "[daemon][icp][kinect]") {
  const std::string test = "icp-fakenect";
  constexpr double kCameraHeightM = 0.55;
  constexpr int kDepthFrames = 150;  // 5 s
  ScratchDir scratch;
  const std::string sequence = scratch.file("seq");
  const travd::Intrinsics ir = travd::kinect::ir_intrinsics_default();
  run_sim(scratch, sequence,
          {"--scene", "lab", "--width", "640", "--height", "480", "--frames", "10", "--speed-mps", "0",
           "--camera-height-m", std::to_string(kCameraHeightM), "--intrinsics",
           std::to_string(ir.fx_px) + "," + std::to_string(ir.fy_px) + "," + std::to_string(ir.cx_px) + "," +
               std::to_string(ir.cy_px)});
  const std::string dump = scratch.file("dump");
  std::filesystem::create_directory(dump);
  FakenectDumpSpec spec;
  spec.depth_frames = kDepthFrames;
  (void)write_fakenect_from_sequence(sequence, dump, spec);

  ShmNameGuard shm(unique_shm_name());
  DaemonTestConfig config;
  config.source = "kinect";
  config.gravity = "kinect";
  config.pose_source = "icp";
  config.camera_z_m = kCameraHeightM;
  config.shm_name = shm.name();
  config.window_cells = 200;
  config.status_socket = scratch.file("status.sock");
  const FinishedRun run = run_until_input_ends(scratch, config, test, 60s,
                                               {std::string("LD_LIBRARY_PATH=") + kFakenectDir, "FAKENECT_PATH=" + dump});
  const nlohmann::json& status = run.status;
  report_figure(test, "pose " + status["pose"].dump());

  const auto& icp = status["pose"]["icp"];
  REQUIRE(icp.is_object());
  CHECK(icp["frames"].get<double>() >= 20);  // a loaded machine may drop live frames: that is the policy
  CHECK(icp["lost"] == 0);
  const auto& position = status["map"]["camera_position_m"];
  REQUIRE(position.is_array());
  const Eigen::Vector3d end(position[0].get<double>(), position[1].get<double>(), position[2].get<double>());
  report_figure(test, "camera after the dump at (" + std::to_string(end.x()) + ", " + std::to_string(end.y()) + ", " +
                          std::to_string(end.z()) + ") m");
  // It started at (0, 0, camera height) and never moved.
  CHECK(end.head<2>().norm() < 0.01);
  CHECK(std::abs(end.z() - kCameraHeightM) < 0.01);
  const travd_shm_header* header = header_of(run.seen.latest_copy);
  REQUIRE(header != nullptr);
  CHECK(header->count_traversable > 1000);
  CHECK(std::abs(median_traversable_height_mm(header)) < 30);
}
