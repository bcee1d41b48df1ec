#include "daemon/label_stage.hpp"

#include "pose/pose_state.hpp"
#include "travd/travd_shm.h"

namespace travd::daemon {

void LabelStage::run(PipelineState& pipeline) {
  while (pipeline.keep_running(Stage::kLabel)) {
    const auto index = pipeline.take(Stage::kLabel);
    if (!index) continue;
    FrameSlot& slot = pipeline.pool.slot(*index);
    const std::int64_t start_ns = monotonic_now_ns();
    pose::PoseQuery query;
    query.capture_time_s = static_cast<double>(slot.capture_time_ns) * 1e-9;
    query.gravity_cam = slot.gravity_cam;
    query.ground_truth_camera_to_map = slot.ground_truth;
    query.imu_camera_to_world = slot.imu_camera_to_world;
    const NormalImage& normals = *pipeline.pool.normals_of(*index);
    query.normals = &normals;
    const pose::PoseEstimate pose = pose_source_.lookup(query);
    pipeline.latest_pose_state.store(pose::pose_state_word(source_kind_, pose), std::memory_order_relaxed);
    if (!pose.usable()) {
      pipeline.counters.without_pose.add();
      if (!slot.gravity_cam) pipeline.counters.without_gravity.add();
      pipeline.pool.release(*index);
      continue;
    }
    slot.camera_to_map = pose.camera_to_map;
    slot.camera_to_map.translation().z() += lift_m_;
    slot.pose_reliable = pose.status == pose::PoseStatus::kGood && !slot.gravity_stale;
    if (!slot.pose_reliable) {
      pipeline.counters.unreliable_pose.add();
      slot.degraded_bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
    }
    step_.run(normals, slot.camera_to_map, slot.labels);
    pipeline.pool.release_normals(*index);  // the fuse stage needs only the labels
    pipeline.finish(Stage::kLabel, slot, start_ns);
    pipeline.hand_on(*index, Stage::kFuse);
  }
}

}  // namespace travd::daemon
