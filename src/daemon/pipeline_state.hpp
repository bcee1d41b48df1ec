// What the daemon's stage threads share, and the plumbing between them.
//
// Purpose: the four stage threads (acquire -> normals -> label -> fuse) own
// their work in structs of their own (acquire_stage.hpp ... fuse_stage.hpp);
// this is everything that crosses between them: the frame pool, one
// Boost.Lockfree spsc ring of pool indices (with its doorbell) into each
// stage after the first, per-stage statistics and message rings, and the
// counters and times the degraded bits are computed from.
//
// Queue policy. kNewest (live input): a stage that finds several frames
// queued takes the newest and releases the older ones, counted as dropped: a
// fresh map beats a complete one. kEvery (a replay paced "fast"): a stage
// takes frames in order and drops none; the source waits for a free slot
// instead, so every frame is processed (back-pressure).
//
// Contract: every ring has room for the whole pool, so hand_on() cannot
// fail. take() waits at most kIdleWait (so stop requests and staleness are
// noticed without frames). Nothing here allocates, locks or blocks beyond that
// wait. Each ring has one producer (the stage before) and one consumer.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>

#include <boost/lockfree/spsc_queue.hpp>

#include "daemon/frame_pool.hpp"
#include "rt/doorbell.hpp"
#include "rt/event_log.hpp"
#include "rt/latency_histogram.hpp"
#include "rt/monotonic_clock.hpp"

namespace travd::daemon {

using rt::monotonic_now_ns;
using namespace std::chrono_literals;

// How long a stage waits for input before it looks at the stop flag and its
// heartbeat again; also the fuse thread's republish period while input is stale.
inline constexpr std::chrono::nanoseconds kIdleWait = 100ms;
// Frames dropped within this window flag the map as overrun.
inline constexpr std::int64_t kOverrunWindowNs = 1'000'000'000;
// Largest ring capacity = largest frame pool (config range [4, 64]).
inline constexpr std::size_t kRingCapacity = 64;

enum class QueuePolicy : std::uint8_t { kNewest, kEvery };

struct StageStats {
  rt::LatencyHistogram work;     // time from taking a frame to handing it on
  rt::RelaxedCounter dropped;    // frames this stage skipped for a newer one
  rt::RelaxedCounter heartbeat;  // loop iterations (progress, for the watchdog)
  rt::RelaxedCounter frames;
  std::atomic<double> cpu_s{0.0};  // the thread's own CPU time, refreshed by itself
};

// Counters of frames and maps, each on its own cache line; any thread adds.
struct FrameCounters {
  rt::RelaxedCounter acquired, pool_exhausted, bad_frames, without_gravity, without_pose, unreliable_pose, fused,
      maps_published, republished_stale, publish_errors, gravity_implausible;
};

class PipelineState {
 public:
  PipelineState(std::size_t pool_slots, const Intrinsics& intrinsics, std::size_t max_columns, QueuePolicy queue_policy)
      : pool(pool_slots, intrinsics, max_columns), policy(queue_policy) {}

  // A stage thread's loop condition; also counts the heartbeat and
  // refreshes the thread's CPU time.
  bool keep_running(Stage stage) noexcept;
  // The next frame queued into `stage` (normals, label or fuse) by the
  // policy; nullopt after kIdleWait without one.
  std::optional<std::uint16_t> take(Stage stage) noexcept;
  // Hands a frame on to `next` (normals, label or fuse).
  void hand_on(std::uint16_t index, Stage next) noexcept;
  // Records a stage's work time for the frame (from start_ns to now).
  void finish(Stage stage, FrameSlot& slot, std::int64_t start_ns) noexcept;
  // A frame was lost for a newer one, or the pool ran dry: the map is overrun.
  void note_overrun() noexcept { last_drop_ns.store(monotonic_now_ns(), std::memory_order_relaxed); }
  // Asks every stage to return; rings their doorbells.
  void request_stop() noexcept;

  [[nodiscard]] StageStats& stats_of(Stage stage) { return stats[static_cast<std::size_t>(stage)]; }
  [[nodiscard]] rt::EventLog& log_of(Stage stage) { return logs[static_cast<std::size_t>(stage)]; }

  FramePool pool;
  const QueuePolicy policy;
  std::array<StageStats, kStageCount> stats;
  std::array<rt::EventLog, kStageCount> logs;
  rt::LatencyHistogram arrival_to_publish;
  FrameCounters counters;
  alignas(64) std::atomic<std::int64_t> last_arrival_ns{0};
  alignas(64) std::atomic<std::int64_t> last_drop_ns{std::numeric_limits<std::int64_t>::min() / 2};
  alignas(64) std::atomic<std::uint32_t> published_degraded_bits{0};
  // The pose_state word (travd_pose_state.h) of the newest frame the label
  // stage looked up; the fuse stage publishes it with each map.
  alignas(64) std::atomic<std::uint32_t> latest_pose_state{0};
  std::atomic<bool> gravity_stale_now{false};
  std::atomic<bool> first_map_published{false};
  alignas(64) std::atomic<bool> stop_requested{false};

 private:
  using IndexRing = boost::lockfree::spsc_queue<std::uint16_t, boost::lockfree::capacity<kRingCapacity>>;
  struct Link {
    IndexRing ring;
    rt::Doorbell bell;
  };
  // Into normals, label and fuse (stage index - 1).
  Link& link_into(Stage stage) { return links_[static_cast<std::size_t>(stage) - 1]; }
  std::array<Link, kStageCount - 1> links_;
};

}  // namespace travd::daemon
