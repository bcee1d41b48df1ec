// The label thread: the frame's pose, then step 3 of pipeline/frame_steps.hpp
// (sparse grid, drop edges, truncated columns, labels).
//
// Owns: the pose source's lookup (it is called from this thread only; with
// pose.source = "icp" it runs the depth odometry on the frame's normals, so
// its cost lands here, ~1 ms, beside the ~3-7 ms of the label step) and the
// policy for frames without a usable pose: not labelled, not fused, counted
// (a frame in the wrong place is worse than none). A pose that is only a
// best guess, or a frame whose gravity is stale, is labelled and flagged
// pose_unreliable.
//
// Contract: run() is the thread's loop; nothing on it allocates, locks or logs.
#pragma once

#include "daemon/pipeline_state.hpp"
#include "pipeline/frame_steps.hpp"
#include "pose/pose_source.hpp"

namespace travd::daemon {

class LabelStage {
 public:
  // lift_m: added to the map z of every pose (pose.source = "none" lifts the
  // camera's own gravity-aligned frame by the mount height, so the floor lies
  // at z = 0 as with the other sources); 0 otherwise.
  // source_kind: what pose_source is, for the published pose_state word.
  LabelStage(const EngineConfig& config, const Intrinsics& intrinsics, pose::PoseSource& pose_source,
             pose::PoseSourceKind source_kind, double lift_m)
      : step_(config, intrinsics), pose_source_(pose_source), source_kind_(source_kind), lift_m_(lift_m) {}

  void run(PipelineState& pipeline);

 private:
  LabelStep step_;
  pose::PoseSource& pose_source_;
  pose::PoseSourceKind source_kind_;
  double lift_m_;
};

}  // namespace travd::daemon
