#include "daemon/pipeline_state.hpp"

#include "rt/thread_placement.hpp"

namespace travd::daemon {

bool PipelineState::keep_running(Stage stage) noexcept {
  StageStats& s = stats_of(stage);
  s.heartbeat.add();
  s.cpu_s.store(rt::current_thread_cpu_time_s(), std::memory_order_relaxed);
  return !stop_requested.load(std::memory_order_relaxed);
}

std::optional<std::uint16_t> PipelineState::take(Stage stage) noexcept {
  Link& link = link_into(stage);
  std::uint16_t index = 0;
  if (!link.ring.pop(index)) {
    link.bell.wait_for(kIdleWait);
    if (!link.ring.pop(index)) return std::nullopt;
  }
  if (policy == QueuePolicy::kEvery) return index;
  // A fresh map beats a complete one: skip to the newest frame queued.
  std::uint16_t newer = 0;
  while (link.ring.pop(newer)) {
    pool.release(index);
    stats_of(stage).dropped.add();
    note_overrun();
    index = newer;
  }
  return index;
}

void PipelineState::hand_on(std::uint16_t index, Stage next) noexcept {
  Link& link = link_into(next);
  link.ring.push(index);  // cannot fail: every ring holds the whole pool
  link.bell.ring();
}

void PipelineState::finish(Stage stage, FrameSlot& slot, std::int64_t start_ns) noexcept {
  const std::int64_t end_ns = monotonic_now_ns();
  StageStats& s = stats_of(stage);
  s.work.record(std::chrono::nanoseconds(end_ns - start_ns));
  s.frames.add();
  slot.stage_end_ns[static_cast<std::size_t>(stage)] = end_ns;
}

void PipelineState::request_stop() noexcept {
  stop_requested.store(true);
  for (Link& link : links_) link.bell.ring();
}

}  // namespace travd::daemon
