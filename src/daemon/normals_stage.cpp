#include "daemon/normals_stage.hpp"

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "travd/travd_shm.h"

namespace travd::daemon {
namespace {

NormalsStep make_step(const NormalsConfig& config, const Intrinsics& intrinsics) {
  try {
    return NormalsStep(config, intrinsics);
  } catch (const std::invalid_argument& e) {
    throw InputError("[normals]", std::string("unusable for this camera: ") + e.what());
  }
}

// Pixels with depth: positive and finite, i.e. 0 < d <= FLT_MAX (NaN fails
// both tests). Written without a branch so that it vectorises: the
// short-circuit form (d > 0 && isfinite(d)) compiled to a scalar loop whose
// branch mispredicts at every depth hole, ~0.2 ms a 640x480 frame (9 % of
// the normals thread on the live path, perf 2026-12-24), ~10x this.
std::size_t count_valid_depth(const std::vector<float>& depth_m) {
  constexpr float kLargest = std::numeric_limits<float>::max();
  std::uint32_t valid = 0;  // a depth image has far fewer than 2^32 pixels
  for (const float d : depth_m) valid += static_cast<std::uint32_t>((d > 0.0f) & (d <= kLargest));
  return valid;
}

}  // namespace

NormalsStage::NormalsStage(const NormalsConfig& config, const Intrinsics& intrinsics)
    : step_(make_step(config, intrinsics)) {}

void NormalsStage::run(PipelineState& pipeline) {
  std::optional<std::uint16_t> buffer;  // claimed before a frame is taken, kept across empty waits
  while (pipeline.keep_running(Stage::kNormals)) {
    if (!buffer) buffer = pipeline.pool.claim_normals();
    if (!buffer) {
      // Both are queued into or being labelled: the label stage is behind
      // and frees one within its frame time. Waiting here, before
      // take(), means the frame taken afterwards is the newest.
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    const auto index = pipeline.take(Stage::kNormals);
    if (!index) continue;
    FrameSlot& slot = pipeline.pool.slot(*index);
    const std::int64_t start_ns = monotonic_now_ns();
    const std::size_t valid = count_valid_depth(slot.depth.depth_m);
    slot.valid_depth_pixels = valid;
    if (static_cast<double>(valid) < kMinValidDepthFraction * static_cast<double>(slot.depth.depth_m.size())) {
      slot.degraded_bits |= TRAVD_SHM_DEGRADED_TRUNCATED_VIEW;
    }
    pipeline.pool.attach_normals(*index, *buffer);
    buffer.reset();
    step_.run(slot.depth, *pipeline.pool.normals_of(*index));
    pipeline.finish(Stage::kNormals, slot, start_ns);
    pipeline.hand_on(*index, Stage::kLabel);
  }
  if (buffer) pipeline.pool.release_normals_buffer(*buffer);
}

}  // namespace travd::daemon
