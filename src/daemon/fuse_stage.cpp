#include "daemon/fuse_stage.hpp"

#include <algorithm>
#include <exception>

#include "core/geometry.hpp"
#include "fuse/map_window.hpp"
#include "pipeline/frame_steps.hpp"
#include "travd/travd_shm.h"

namespace travd::daemon {
namespace {

// The map snapshot for the status socket is refreshed at most this often.
constexpr std::int64_t kSnapshotPeriodNs = 200'000'000;

MapSummary initial_summary(int width_cells, int height_cells) {
  MapSummary initial;
  initial.states.assign(static_cast<std::size_t>(width_cells) * static_cast<std::size_t>(height_cells),
                        static_cast<std::uint8_t>(CellState::kUnobserved));
  return initial;
}

}  // namespace

FuseStage::FuseStage(const EngineConfig& config, std::unique_ptr<ShmMapWriter> shm,
                     std::unique_ptr<udp::UdpMapSender> udp_sender, int snapshot_width_cells, int snapshot_height_cells,
                     const DegradedInputs& degraded)
    : summary(initial_summary(snapshot_width_cells, snapshot_height_cells)),
      map_(make_map(config)),
      shm_(std::move(shm)),
      udp_sender_(std::move(udp_sender)),
      snapshot_width_cells_(snapshot_width_cells),
      snapshot_height_cells_(snapshot_height_cells),
      degraded_(degraded),
      snapshot_states_(initial_summary(snapshot_width_cells, snapshot_height_cells).states) {
  // 1024 tiles of 64 x 64 cells: an area of about 80 m x 80 m at 4 cm before
  // the map has to grow (the one allocation fusion may make).
  map_.reserve_tiles(1024);
}

std::uint32_t FuseStage::current_degraded_bits(const PipelineState& pipeline, std::int64_t now_ns) const {
  std::uint32_t bits = 0;
  const auto stale_ns = static_cast<std::int64_t>(degraded_.input_stale_s * 1e9);
  if (now_ns - pipeline.last_arrival_ns.load(std::memory_order_relaxed) > stale_ns || !degraded_.source->streaming()) {
    bits |= TRAVD_SHM_DEGRADED_INPUT_STALE;
  }
  if (now_ns - pipeline.last_drop_ns.load(std::memory_order_relaxed) < kOverrunWindowNs) {
    bits |= TRAVD_SHM_DEGRADED_OVERRUN;
  }
  if (pipeline.gravity_stale_now.load(std::memory_order_relaxed)) bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
  // Also without new depth frames: a republished map must say when the IMU went silent.
  if (degraded_.can != nullptr &&
      CanImuReader::monotonic_now_s() - degraded_.can->last_gravity_message_s() > degraded_.can_stale_after_s) {
    bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
  }
  return bits;
}

void FuseStage::fill_summary(std::int64_t now_ns, std::int64_t capture_ns, std::uint32_t bits) {
  MapSummary& out = summary.back();
  out.map_sequence = map_sequence_;
  out.observed_cells = map_.observed_cells();
  out.capture_time_ns = capture_ns;
  out.publish_time_ns = now_ns;
  out.degraded_bits = bits;
  out.camera_position_m = last_camera_position_m_;
  out.camera_heading_rad = camera_heading_rad(last_camera_orientation_.toRotationMatrix());
  if (udp_sender_) out.udp = udp_sender_->counters();
  if (now_ns - last_snapshot_ns_ >= kSnapshotPeriodNs) {
    // The cell states for `travctl snapshot`, at a few Hz: a pass over the
    // window costs about as much as fusing a frame.
    last_snapshot_ns_ = now_ns;
    const WindowPlacement window = place_window(
        map_.cell_m(), last_camera_position_m_.head<2>(), static_cast<std::uint16_t>(snapshot_width_cells_),
        static_cast<std::uint16_t>(snapshot_height_cells_));
    snapshot_min_ix_ = window.min_ix;
    snapshot_min_iy_ = window.min_iy;
    for_each_window_cell(map_, window.min_ix, window.min_iy, snapshot_width_cells_, snapshot_height_cells_,
                         [this](std::size_t k, const MapCell* cell) {
                           snapshot_states_[k] = static_cast<std::uint8_t>(map_.state_of(cell));
                         });
  }
  // The triple buffer's slots rotate, so the back slot may hold an older
  // window: copy the current one in (a memcpy of the preallocated window).
  out.window_min_ix = snapshot_min_ix_;
  out.window_min_iy = snapshot_min_iy_;
  std::copy(snapshot_states_.begin(), snapshot_states_.end(), out.states.begin());
  summary.publish();
}

void FuseStage::publish(PipelineState& pipeline, const FrameSlot* slot, std::int64_t now_ns) {
  std::uint32_t bits = current_degraded_bits(pipeline, now_ns);
  std::int64_t capture_ns = last_publish_capture_ns_;
  if (slot != nullptr) {
    bits |= slot->degraded_bits;
    last_frame_bits_ = slot->degraded_bits;
    capture_ns = slot->capture_time_ns;
    last_camera_position_m_ = slot->camera_to_map.translation();
    last_camera_orientation_ = Eigen::Quaterniond(slot->camera_to_map.rotation());
  } else {
    bits |= last_frame_bits_ & TRAVD_SHM_DEGRADED_TRUNCATED_VIEW;
  }
  RobotPose robot;
  robot.position_m = last_camera_position_m_;
  robot.orientation = last_camera_orientation_;
  robot.pose_state = pipeline.latest_pose_state.load(std::memory_order_relaxed);
  ++map_sequence_;
  // A pose no window can be placed at (non-finite, or beyond the map's index
  // range) must not silence the outputs: both keep the window where the
  // robot last was placeable, flagged, and the episode is counted and logged
  // once when it starts and once when it ends.
  if (placeable(robot.position_m)) {
    if (holding_window_) {
      holding_window_ = false;
      pipeline.log_of(Stage::kFuse)
          .post("map window follows the camera again at (%.3f, %.3f) m after %llu maps held",
                robot.position_m.x(), robot.position_m.y(), static_cast<unsigned long long>(held_maps_));
    }
    last_placeable_ = robot;
  } else {
    if (!holding_window_) {
      holding_window_ = true;
      held_maps_ = 0;
      pipeline.log_of(Stage::kFuse)
          .post("map %llu: camera position (%g, %g, %g) m cannot place the map window; held at (%.3f, %.3f) m "
                "and flagged window_held",
                static_cast<unsigned long long>(map_sequence_), robot.position_m.x(), robot.position_m.y(),
                robot.position_m.z(), last_placeable_.position_m.x(), last_placeable_.position_m.y());
    }
    ++held_maps_;
    pipeline.counters.publish_errors.add();
    bits |= TRAVD_SHM_DEGRADED_WINDOW_HELD;
    robot = last_placeable_;
  }
  try {
    if (shm_) {
      shm_->publish(map_, robot.position_m.x(), robot.position_m.y(), robot, static_cast<std::uint64_t>(capture_ns),
                    bits);
    }
  } catch (const std::exception& e) {
    // Unreachable once placeable() said yes; kept so that a writer's refusal
    // can never end the thread. Counted; logged once.
    pipeline.counters.publish_errors.add();
    if (!shm_failure_logged_) {
      shm_failure_logged_ = true;
      pipeline.log_of(Stage::kFuse)
          .post("shm: map %llu not published: %s", static_cast<unsigned long long>(map_sequence_), e.what());
    }
  }
  if (udp_sender_) {
    udp_sender_->publish(map_, robot.position_m.head<2>(), static_cast<std::uint64_t>(capture_ns), bits,
                         map_sequence_, robot.pose_state);
  }
  last_publish_capture_ns_ = capture_ns;
  pipeline.published_degraded_bits.store(bits, std::memory_order_relaxed);
  pipeline.counters.maps_published.add();
  fill_summary(now_ns, capture_ns, bits);
  if (!have_published_) {
    have_published_ = true;
    pipeline.first_map_published.store(true, std::memory_order_release);
  }
}

bool FuseStage::placeable(const Eigen::Vector3d& position_m) const noexcept {
  // The largest window an output may have: a centre it places exactly, every
  // smaller window places exactly too.
  constexpr auto kMaxSide = static_cast<int>(TRAVD_SHM_MAX_SIDE_CELLS);
  return position_m.allFinite() &&
         place_window(map_.cell_m(), position_m.head<2>(), kMaxSide, kMaxSide).exact;
}

void FuseStage::run(PipelineState& pipeline) {
  std::int64_t last_publish_ns = 0;
  std::int64_t last_beat_ns = 0;
  while (pipeline.keep_running(Stage::kFuse)) {
    const auto index = pipeline.take(Stage::kFuse);
    const std::int64_t now_ns = monotonic_now_ns();
    // The shm liveness rule (travd_shm.h): heartbeat_ns advances at least
    // every TRAVD_SHM_HEARTBEAT_PERIOD_MS while this thread runs, maps or
    // not; take() returns at least every kIdleWait, so it keeps the period.
    static_assert(kIdleWait.count() <= TRAVD_SHM_HEARTBEAT_PERIOD_MS * 1'000'000LL);
    if (last_publish_ns > last_beat_ns) last_beat_ns = last_publish_ns;
    if (shm_ && now_ns - last_beat_ns >= kIdleWait.count()) {
      shm_->heartbeat();
      last_beat_ns = now_ns;
    }
    if (!index) {
      // No frame: keep the controllers' view honest. Once input is stale the
      // last map is republished with the reason, so a reader sees it at once
      // (and sees the daemon alive) instead of guessing from the map's age.
      if (have_published_ && (current_degraded_bits(pipeline, now_ns) & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0 &&
          now_ns - last_publish_ns >= kIdleWait.count()) {
        publish(pipeline, nullptr, now_ns);
        pipeline.counters.republished_stale.add();
        last_publish_ns = now_ns;
      }
      continue;
    }
    FrameSlot& slot = pipeline.pool.slot(*index);
    fuse_step(map_, slot.labels);
    pipeline.counters.fused.add();
    publish(pipeline, &slot, now_ns);
    last_publish_ns = now_ns;
    pipeline.arrival_to_publish.record(std::chrono::nanoseconds(monotonic_now_ns() - slot.arrival_time_ns));
    pipeline.finish(Stage::kFuse, slot, now_ns);
    pipeline.pool.release(*index);
  }
}

}  // namespace travd::daemon
