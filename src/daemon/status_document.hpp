// The status document: what `travctl status` shows and the status socket
// serves, built in one place.
//
// Purpose: the field engineer's view of the daemon, as newline-delimited
// JSON: state, degraded reasons, frame counters, per-stage latency and CPU,
// the source, gravity, CAN, pose, the map window and the outputs. Each
// subsystem's counters are turned into JSON by one function here, beside the
// others; Daemon::status() and the socket serve the same build_status().
//
// Contract: housekeeping thread only (it reads the fuse and acquire threads'
// triple-buffered summaries through the copies it holds). Allocates freely:
// it never runs on a stage thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "acquire/can_imu.hpp"
#include "config/config.hpp"
#include "daemon/acquire_stage.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/fuse_stage.hpp"
#include "daemon/pipeline_state.hpp"
#include "pose/pose_source.hpp"
#include "rt/thread_placement.hpp"

namespace travd::daemon {

// Everything the document is built from (borrowed for one build).
struct StatusInputs {
  const TravdConfig& config;
  const PipelineState& pipeline;
  const DepthSource& source;
  const CanImuReader* can;                       // nullptr without the IMU
  const CanControllerDiagnostics& can_controller;  // refreshed every few seconds by the caller
  const pose::PoseSource& pose_source;
  const rt::ThreadPlacementReport& placement;
  const FuseStage& fuse;
  const MapSummary& map;         // the fuse thread's latest summary
  const GravityReport& gravity;  // the acquisition thread's latest choice
  MountLimits mount_limits;
  std::int64_t now_ns = 0;
  double uptime_s = 0.0;
  const char* state = "starting";  // "starting" | "running" | "stopping"
  double rate_hz = 0.0;
};

nlohmann::json build_status(const StatusInputs& in);

// Names of TRAVD_SHM_DEGRADED_* bits, for status and logs.
std::vector<std::string> degraded_reasons(std::uint32_t bits);

// "kinect", "imu_held", ... : where the gravity in use came from.
std::string gravity_origin_name(GravityOrigin origin, const char* source_name);

}  // namespace travd::daemon
