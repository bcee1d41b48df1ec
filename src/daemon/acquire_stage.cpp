#include "daemon/acquire_stage.hpp"

#include <cmath>
#include <thread>

namespace travd::daemon {

void AcquireStage::pick_gravity(PipelineState& pipeline, FrameSlot& slot) {
  // slot.gravity_cam holds what the source itself measured (replay file or
  // Kinect accelerometer, read with the frame); the IMU, when configured,
  // takes precedence.
  slot.gravity_stale = false;
  slot.gravity_time_ns = slot.arrival_time_ns;
  slot.imu_camera_to_world.reset();
  GravityOrigin origin = slot.gravity_cam ? GravityOrigin::kSource : GravityOrigin::kNone;
  if (can_ != nullptr) {
    const double now_s = CanImuReader::monotonic_now_s();
    const GravityEstimate imu = can_->gravity_lock_free(now_s);
    const GravityChoice choice = choose_gravity(imu, slot.gravity_cam, fallback_to_source_);
    slot.gravity_cam = choice.gravity_cam;
    slot.gravity_stale = choice.stale;
    origin = origin_of(choice);
    if ((origin == GravityOrigin::kImu || origin == GravityOrigin::kImuHeld) && std::isfinite(imu.age_s)) {
      slot.gravity_time_ns = static_cast<std::int64_t>((now_s - imu.age_s) * 1e9);
    }
    if (origin == GravityOrigin::kImu && imu.source == GravitySource::kOrientation) {
      slot.imu_camera_to_world = imu.camera_to_world;
    }
  } else if (!slot.gravity_cam) {
    slot.gravity_stale = true;
  }
  GravityReport& report = gravity_report.back();
  report.origin = origin;
  report.reading_time_ns = slot.gravity_time_ns;
  report.present = slot.gravity_cam.has_value();
  report.gravity_cam = slot.gravity_cam.value_or(Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  report.check = report.present ? check_gravity_against_mount(*slot.gravity_cam, limits_) : GravityCheck{};
  if (report.present && !report.check.plausible()) {
    // Not used: a frame labelled with it would be wrong everywhere.
    slot.gravity_cam.reset();
    slot.imu_camera_to_world.reset();
    slot.gravity_stale = true;
    pipeline.counters.gravity_implausible.add();
  }
  gravity_report.publish();
  pipeline.gravity_stale_now.store(slot.gravity_stale, std::memory_order_relaxed);
}

void AcquireStage::run(PipelineState& pipeline) {
  constexpr int kNone = -1;
  int index = kNone;  // the slot being filled, kept across empty waits
  bool ended_logged = false;
  bool exhausted = false;  // in an episode of every slot in flight (counted once)
  rt::EventLog& log = pipeline.log_of(Stage::kAcquire);
  while (pipeline.keep_running(Stage::kAcquire)) {
    if (index == kNone) {
      const auto claimed = pipeline.pool.claim();
      if (!claimed) {
        // Every slot is in flight: the pipeline is behind. Wait for one
        // rather than spin; a live driver drops frames meanwhile (it counts
        // them), this counts the episodes.
        if (!exhausted) pipeline.counters.pool_exhausted.add();
        exhausted = true;
        if (pipeline.policy == QueuePolicy::kNewest) pipeline.note_overrun();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      exhausted = false;
      index = *claimed;
    }
    const auto slot_index = static_cast<std::uint16_t>(index);
    FrameSlot& slot = pipeline.pool.slot(slot_index);
    const NextResult result = source_.next(slot, kIdleWait);
    if (result == NextResult::kNothing) continue;
    if (result == NextResult::kEnded) {
      if (!ended_logged) log.post("source: %s ended; serving the last map, flagged input_stale", source_.name());
      ended_logged = true;
      continue;
    }
    if (result == NextResult::kBadFrame || result == NextResult::kBadFrameAgain) {
      pipeline.counters.bad_frames.add();
      if (result == NextResult::kBadFrame) log.post("source: %s", source_.error());
      continue;
    }
    const std::int64_t start_ns = slot.arrival_time_ns;
    slot.sequence = pipeline.counters.acquired.get();
    pipeline.counters.acquired.add();
    slot.degraded_bits = 0;
    pick_gravity(pipeline, slot);
    // When a frame came, not when it was due: a replay behind its schedule
    // still delivers (input_stale means nothing arrives).
    pipeline.last_arrival_ns.store(monotonic_now_ns(), std::memory_order_relaxed);
    pipeline.finish(Stage::kAcquire, slot, start_ns);
    pipeline.hand_on(slot_index, Stage::kNormals);
    index = kNone;
  }
  if (index != kNone) pipeline.pool.release(static_cast<std::uint16_t>(index));
}

}  // namespace travd::daemon
