// The normals thread: step 1 of pipeline/frame_steps.hpp on each frame, and
// the "truncated view" flag for frames with too little depth.
//
// Contract: run() is the thread's loop; nothing on it allocates, locks or logs.
#pragma once

#include "daemon/pipeline_state.hpp"
#include "pipeline/frame_steps.hpp"

namespace travd::daemon {

// Below this share of pixels with depth the view is called truncated.
inline constexpr double kMinValidDepthFraction = 0.25;

class NormalsStage {
 public:
  // Throws InputError "[normals]: unusable for this camera: ..." when the
  // normals config cannot serve these intrinsics.
  NormalsStage(const NormalsConfig& config, const Intrinsics& intrinsics);
  void run(PipelineState& pipeline);

 private:
  NormalsStep step_;
};

}  // namespace travd::daemon
