// The fuse thread: step 4 of pipeline/frame_steps.hpp (the Bayes map), then
// publishing the map on shm and UDP with its degraded bits, and a summary of
// it for housekeeping.
//
// Owns: the map, the shm writer, the UDP sender, the snapshot window for
// `travctl snapshot`. Fusion and publishing share this thread: fusing a frame
// costs ~0.1 ms, and a separate publisher would need its own copy of the map
// window every frame, as large as the publish itself.
//
// Degraded bits (TRAVD_SHM_DEGRADED_*) of a published map: the frame's own
// (truncated view, unreliable pose) OR the pipeline's now: input stale (no
// frame for daemon.input_stale_s, or the source not streaming), overrun (a
// frame dropped within the last second), pose unreliable (gravity stale, or
// the IMU silent for can.stale_after_s even without new frames).
//
// Contract: run() is the thread's loop. While input is stale the last map is
// republished every kIdleWait with the reason, so a reader sees it at once.
// The shm heartbeat (travd_shm.h's liveness rule) advances at least every
// kIdleWait whether maps are published or not. A camera position no window
// can be placed at (non-finite, absurd) never silences the outputs: the
// window is held where the camera last was placeable and flagged
// TRAVD_SHM_DEGRADED_WINDOW_HELD, each such map counted in publish_errors,
// the episode's start and end logged once each.
// Steady state allocates nothing (the map may grow a tile when the robot
// enters new ground); shm and UDP make one system call each per publish; a
// publish that fails is counted and logged through the event ring.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "acquire/can_imu.hpp"
#include "core/triple_buffer.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/pipeline_state.hpp"
#include "fuse/traversability_map.hpp"
#include "pipeline/frame_steps.hpp"
#include "shm/shm_map.hpp"
#include "udp/udp_map.hpp"

namespace travd::daemon {

// What the fuse thread tells housekeeping about the map (triple-buffered).
struct MapSummary {
  std::uint64_t map_sequence = 0;
  std::size_t observed_cells = 0;
  std::int64_t capture_time_ns = 0;
  std::int64_t publish_time_ns = 0;
  std::uint32_t degraded_bits = 0;
  Eigen::Vector3d camera_position_m = Eigen::Vector3d::Zero();
  double camera_heading_rad = 0.0;  // core/geometry.hpp camera_heading_rad(), for the pictures
  std::int32_t window_min_ix = 0;
  std::int32_t window_min_iy = 0;
  std::vector<std::uint8_t> states;  // snapshot window, row 0 = lowest y; sized at start
  udp::UdpSenderCounters udp;        // the sender's counters belong to the fuse thread: a copy
};

// What the degraded bits are computed from, besides the pipeline's times.
struct DegradedInputs {
  const DepthSource* source = nullptr;
  const CanImuReader* can = nullptr;  // the IMU when configured
  double input_stale_s = 0.5;
  double can_stale_after_s = 0.5;
};

class FuseStage {
 public:
  // config: the per-frame method's (the map is made by make_map()).
  FuseStage(const EngineConfig& config, std::unique_ptr<ShmMapWriter> shm,
            std::unique_ptr<udp::UdpMapSender> udp_sender, int snapshot_width_cells, int snapshot_height_cells,
            const DegradedInputs& degraded);

  void run(PipelineState& pipeline);

  // The degraded bits of a map published now (any thread).
  [[nodiscard]] std::uint32_t current_degraded_bits(const PipelineState& pipeline, std::int64_t now_ns) const;

  [[nodiscard]] const TraversabilityMap& map() const { return map_; }  // fuse thread, or after stop
  [[nodiscard]] const ShmMapWriter* shm() const { return shm_.get(); }
  [[nodiscard]] const udp::UdpMapSender* udp_sender() const { return udp_sender_.get(); }
  [[nodiscard]] int snapshot_width_cells() const { return snapshot_width_cells_; }
  [[nodiscard]] int snapshot_height_cells() const { return snapshot_height_cells_; }
  // Marks the shm map WRITER_STOPPED and unlinks its name (after the thread stopped).
  void close_shm() { shm_.reset(); }

  TripleBuffer<MapSummary> summary;  // fuse thread -> housekeeping

 private:
  void publish(PipelineState& pipeline, const FrameSlot* slot, std::int64_t now_ns);
  void fill_summary(std::int64_t now_ns, std::int64_t capture_ns, std::uint32_t bits);
  [[nodiscard]] bool placeable(const Eigen::Vector3d& position_m) const noexcept;

  TraversabilityMap map_;
  std::unique_ptr<ShmMapWriter> shm_;
  std::unique_ptr<udp::UdpMapSender> udp_sender_;
  int snapshot_width_cells_;
  int snapshot_height_cells_;
  DegradedInputs degraded_;

  std::uint64_t map_sequence_ = 0;
  std::int64_t last_publish_capture_ns_ = 0;
  std::int64_t last_snapshot_ns_ = std::numeric_limits<std::int64_t>::min() / 2;
  Eigen::Vector3d last_camera_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_camera_orientation_ = Eigen::Quaterniond::Identity();
  std::uint32_t last_frame_bits_ = 0;
  bool have_published_ = false;
  RobotPose last_placeable_;        // the pose the window is held at while holding_window_
  bool holding_window_ = false;
  std::uint64_t held_maps_ = 0;     // in the current episode
  bool shm_failure_logged_ = false;
  std::vector<std::uint8_t> snapshot_states_;  // the current snapshot window
  std::int32_t snapshot_min_ix_ = 0;
  std::int32_t snapshot_min_iy_ = 0;
};

}  // namespace travd::daemon
