// The acquisition thread: a frame from the depth source into a pool slot,
// with the gravity it is to be labelled with.
//
// Owns: the choice of gravity (IMU over CAN first when configured, the
// source's own reading as fallback or primary) and the mount guard that
// refuses gravity the mount cannot have (daemon/gravity_choice.hpp). The
// gravity of the latest frame goes to housekeeping in a triple buffer.
//
// Contract: run() is the thread's loop; it returns once the pipeline is
// asked to stop. It allocates nothing itself (a replay source decodes PNGs
// with libpng, which does). When every pool slot is in flight it waits for
// one (1 ms sleeps) and counts the episode; under QueuePolicy::kNewest that
// also flags the map overrun (the driver is dropping frames meanwhile).
#pragma once

#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "acquire/can_imu.hpp"
#include "core/triple_buffer.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/gravity_choice.hpp"
#include "daemon/pipeline_state.hpp"

namespace travd::daemon {

// The gravity the acquisition thread chose for its latest frame.
struct GravityReport {
  GravityOrigin origin = GravityOrigin::kNone;
  Eigen::Vector3d gravity_cam = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::int64_t reading_time_ns = 0;
  GravityCheck check;  // verdict kUnusable while there is no gravity
  bool present = false;
};

class AcquireStage {
 public:
  // can: the IMU reader when daemon.gravity = "imu", else nullptr.
  AcquireStage(DepthSource& source, CanImuReader* can, bool fallback_to_source, const MountLimits& limits)
      : source_(source), can_(can), fallback_to_source_(fallback_to_source), limits_(limits) {}

  void run(PipelineState& pipeline);

  TripleBuffer<GravityReport> gravity_report;  // acquire thread -> housekeeping

 private:
  void pick_gravity(PipelineState& pipeline, FrameSlot& slot);

  DepthSource& source_;
  CanImuReader* can_;
  bool fallback_to_source_;
  MountLimits limits_;
};

}  // namespace travd::daemon
