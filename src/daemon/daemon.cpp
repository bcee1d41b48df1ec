#include "daemon/daemon.hpp"

#include <pthread.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include <boost/lockfree/spsc_queue.hpp>

#include "acquire/can_imu.hpp"
#include "core/error.hpp"
#include "core/triple_buffer.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/frame_pool.hpp"
#include "daemon/gravity_choice.hpp"
#include "fuse/traversability_map.hpp"
#include "grid/sparse_grid.hpp"
#include "label/drop_edges.hpp"
#include "label/labeller.hpp"
#include "normals/normals.hpp"
#include "pose/pose_source.hpp"
#include "rt/doorbell.hpp"
#include "rt/latency_histogram.hpp"
#include "rt/thread_placement.hpp"
#include "shm/shm_map.hpp"
#include "status/status_server.hpp"
#include "travd/travd_shm.h"
#include "udp/udp_map.hpp"

namespace travd::daemon {
namespace {

using namespace std::chrono_literals;

// How long a stage waits for input before it looks at the stop flag and its
// heartbeat again; also the fuse thread's republish period while input is stale.
constexpr std::chrono::nanoseconds kIdleWait = 100ms;
// Frames dropped within this window flag the map as overrun.
constexpr std::int64_t kOverrunWindowNs = 1'000'000'000;
// Below this share of pixels with depth the view is called truncated.
constexpr double kMinValidDepthFraction = 0.25;
// The map snapshot for the status socket is refreshed at most this often.
constexpr std::int64_t kSnapshotPeriodNs = 200'000'000;
// The CAN controller's state (netlink) is queried at most this often.
constexpr std::int64_t kControllerQueryPeriodNs = 5'000'000'000;
// Largest ring capacity = largest frame pool (config range [4, 64]).
constexpr std::size_t kRingCapacity = 64;

using IndexRing = boost::lockfree::spsc_queue<std::uint16_t, boost::lockfree::capacity<kRingCapacity>>;

// One message from a stage thread: fixed size, so posting it is a copy into a
// preallocated ring, never an allocation or a write to stderr.
struct LogLine {
  char text[240];
};

class EventLog {
 public:
  // printf-style; false (and counted) when the ring is full.
  bool post(const char* format, ...) noexcept __attribute__((format(printf, 2, 3))) {
    LogLine line;
    va_list args;
    va_start(args, format);
    std::vsnprintf(line.text, sizeof line.text, format, args);
    va_end(args);
    if (!ring_.push(line)) {
      lost_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }
  template <typename Sink>
  void drain(Sink&& sink) {
    LogLine line;
    while (ring_.pop(line)) sink(line.text);
  }
  [[nodiscard]] std::uint64_t lost() const { return lost_.load(std::memory_order_relaxed); }

 private:
  boost::lockfree::spsc_queue<LogLine, boost::lockfree::capacity<32>> ring_;
  std::atomic<std::uint64_t> lost_{0};
};

struct StageStats {
  rt::LatencyHistogram work;  // time from taking a frame to handing it on
  rt::RelaxedCounter dropped;  // frames this stage skipped for a newer one
  rt::RelaxedCounter heartbeat;  // loop iterations (progress, for the watchdog)
  rt::RelaxedCounter frames;
  std::atomic<double> cpu_s{0.0};  // the thread's own CPU time, refreshed by itself
};

// What the fuse thread tells housekeeping about the map (triple-buffered).
struct MapSummary {
  std::uint64_t map_sequence = 0;
  std::size_t observed_cells = 0;
  std::int64_t capture_time_ns = 0;
  std::int64_t publish_time_ns = 0;
  std::uint32_t degraded_bits = 0;
  Eigen::Vector3d camera_position_m = Eigen::Vector3d::Zero();
  std::int32_t window_min_ix = 0;
  std::int32_t window_min_iy = 0;
  std::vector<std::uint8_t> states;  // snapshot window, row 0 = lowest y; sized at start
  udp::UdpSenderCounters udp;        // the sender's counters belong to the fuse thread: a copy
};

// Names of TRAVD_SHM_DEGRADED_* bits, for status and logs.
std::vector<std::string> degraded_reasons(std::uint32_t bits) {
  std::vector<std::string> reasons;
  if ((bits & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0) reasons.emplace_back("input_stale");
  if ((bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) != 0) reasons.emplace_back("pose_unreliable");
  if ((bits & TRAVD_SHM_DEGRADED_TRUNCATED_VIEW) != 0) reasons.emplace_back("truncated_view");
  if ((bits & TRAVD_SHM_DEGRADED_OVERRUN) != 0) reasons.emplace_back("overrun");
  if ((bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0) reasons.emplace_back("writer_stopped");
  return reasons;
}

nlohmann::json histogram_json(const rt::LatencyHistogram& histogram) {
  const rt::LatencySnapshot s = histogram.snapshot();
  nlohmann::json out = {{"count", s.count}};
  if (s.count > 0) {
    out["p50_ms"] = s.percentile_ms(0.50);
    out["p99_ms"] = s.percentile_ms(0.99);
    out["max_ms"] = s.max_ms();
    out["mean_ms"] = s.mean_ms();
  } else {
    out["p50_ms"] = nullptr;
    out["p99_ms"] = nullptr;
    out["max_ms"] = nullptr;
    out["mean_ms"] = nullptr;
  }
  return out;
}

pose::PoseConfig pose_config(const TravdConfig& config) {
  pose::PoseConfig p;
  p.source = *pose::parse_pose_source_kind(config.pose.source);  // the config parser checked the choice
  p.udp_listen_host = config.pose.udp_listen_host;
  p.udp_port = static_cast<std::uint16_t>(config.pose.udp_port);
  p.max_interpolation_gap_s = config.pose.max_interpolation_gap_s;
  p.max_extrapolation_s = config.pose.max_extrapolation_s;
  p.mount.camera_x_m = config.pose.camera_x_m;
  p.mount.camera_y_m = config.pose.camera_y_m;
  p.mount.camera_z_m = config.pose.camera_z_m;
  p.mount.camera_yaw_deg = config.pose.camera_yaw_deg;
  return p;
}

CanImuConfig can_config(const TravdConfig& config) {
  CanImuConfig c;
  c.interface_name = config.can.interface;
  c.xsens.acceleration_id = static_cast<std::uint32_t>(config.can.acceleration_id);
  c.xsens.quaternion_id = static_cast<std::uint32_t>(config.can.quaternion_id);
  c.xsens.sample_time_id = static_cast<std::uint32_t>(config.can.sample_time_id);
  c.xsens.status_word_id = static_cast<std::uint32_t>(config.can.status_word_id);
  c.xsens.acceleration_mps2_per_lsb = config.can.acceleration_mps2_per_lsb;
  c.xsens.quaternion_per_lsb = config.can.quaternion_per_lsb;
  c.gravity.imu_to_camera_rotation = rotation_from_axes(config.can.imu_axes_in_camera, "can.imu_axes_in_camera");
  c.gravity.stale_after_s = config.can.stale_after_s;
  c.gravity.acceleration_time_constant_s = config.can.acceleration_time_constant_s;
  c.gravity.require_filter_valid = config.can.require_filter_valid;
  return c;
}

const char* to_string(GravitySource source) {
  switch (source) {
    case GravitySource::kNone: return "none";
    case GravitySource::kOrientation: return "orientation";
    case GravitySource::kAcceleration: return "acceleration";
  }
  return "?";
}

}  // namespace

// ------------------------------------------------------------ state

struct Daemon::Impl {
  Impl(const TravdConfig& c, std::string text, std::unique_ptr<DepthSource> depth_source);

  // Stage loops.
  void acquire_loop();
  void normals_loop();
  void label_loop();
  void fuse_loop();

  // Takes the newest frame from ring (dropping older ones); nullopt after kIdleWait.
  std::optional<std::uint16_t> take_newest(IndexRing& ring, rt::Doorbell& bell, StageStats& stats);
  void hand_on(std::uint16_t index, IndexRing& ring, rt::Doorbell& bell);
  void finish_stage(Stage stage, FrameSlot& slot, std::int64_t start_ns);
  void pick_gravity(FrameSlot& slot);
  void publish(const FrameSlot* slot, std::int64_t now_ns);
  std::uint32_t current_degraded_bits(std::int64_t now_ns) const;
  void fill_summary(std::int64_t now_ns, const Eigen::Vector3d& camera_position_m, std::int64_t capture_ns,
                    std::uint32_t bits);
  void run_stage_thread(std::size_t slot, void (Impl::*loop)());

  nlohmann::json status_document() const;
  void print_logs();
  void log_counter_changes(const MapSummary& latest);

  TravdConfig config;
  std::string config_text;
  std::unique_ptr<DepthSource> source;
  Intrinsics intrinsics;
  std::unique_ptr<CanImuReader> can;
  std::unique_ptr<pose::PoseSource> pose_source;
  bool no_pose_source = false;  // pose.source = "none"
  bool gravity_fallback_to_source = false;  // daemon.gravity_fallback = "kinect", read once
  FramePool pool;

  // Per-stage work objects, each touched by its own thread only.
  NormalEstimator normal_estimator;
  SparseGrid grid;
  Labeller labeller;
  std::vector<DropEdge> drops;
  std::vector<TruncatedColumn> truncated;
  TraversabilityMap map;
  std::unique_ptr<ShmMapWriter> shm;
  std::unique_ptr<udp::UdpMapSender> udp_sender;
  std::unique_ptr<StatusServer> status_server;
  int snapshot_width_cells;
  int snapshot_height_cells;

  IndexRing to_normals, to_label, to_fuse;
  rt::Doorbell normals_bell, label_bell, fuse_bell;
  std::array<StageStats, kStageCount> stats;
  rt::LatencyHistogram arrival_to_publish;
  std::array<EventLog, kStageCount> logs;

  // Counters shared across threads, each on its own line.
  rt::RelaxedCounter frames_acquired, pool_exhausted, bad_frames, frames_without_gravity, frames_without_pose,
      frames_unreliable_pose, frames_fused, maps_published, republished_stale, publish_errors;
  alignas(64) std::atomic<std::int64_t> last_arrival_ns{0};
  alignas(64) std::atomic<std::int64_t> last_drop_ns{std::numeric_limits<std::int64_t>::min() / 2};
  alignas(64) std::atomic<std::uint32_t> published_degraded_bits{0};
  std::atomic<bool> gravity_stale_now{false};
  alignas(64) std::atomic<bool> stop_requested{false};

  // Fuse thread state.
  std::uint64_t map_sequence = 0;
  std::int64_t last_publish_capture_ns = 0;
  std::int64_t last_snapshot_ns = 0;
  Eigen::Vector3d last_camera_position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_camera_orientation = Eigen::Quaterniond::Identity();
  std::uint32_t last_frame_bits = 0;
  bool have_published = false;
  TripleBuffer<MapSummary> summary;
  std::vector<std::uint8_t> snapshot_states;  // fuse thread's current snapshot window
  std::int32_t snapshot_min_ix = 0;
  std::int32_t snapshot_min_iy = 0;
  std::atomic<bool> first_map_published{false};

  // Threads.
  rt::ThreadPlacementReport placement;
  std::array<std::thread, kStageCount> threads;
  std::jthread can_thread;
  bool started = false;
  bool stopped = false;

  // Housekeeping state (its thread only).
  std::array<std::uint64_t, kStageCount> heartbeat_baseline{};
  std::int64_t started_ns = 0;
  std::int64_t rate_window_start_ns = 0;
  std::uint64_t rate_window_start_published = 0;
  double rate_hz = 0.0;
  bool placement_reported = false;
  std::uint64_t logged_udp_errors = 0;
  int logged_udp_errno = 0;
  std::string logged_source_state;
  std::uint64_t logged_can_errors = 0;
  bool logged_gravity_stale = false;
  mutable CanControllerDiagnostics controller_cache;
  mutable std::int64_t controller_queried_ns = std::numeric_limits<std::int64_t>::min() / 2;
  PublishedSnapshot<nlohmann::json> published_status;
  PublishedSnapshot<CellStateSnapshot> published_cells;
  std::uint64_t snapshot_sequence = 0;
};

namespace {

std::size_t max_columns_for(const TravdConfig& config) {
  // A frame's x-y footprint within the sensor range, in columns, with margin.
  const double extent_cells = 2.0 * config.normals.max_depth_m / config.grid.cell_m + 4.0;
  return static_cast<std::size_t>(extent_cells * extent_cells);
}

std::vector<rt::ThreadRequest> thread_requests(const ThreadsConfig& t) {
  return {{"travd-acquire", {t.acquire_cpu, t.acquire_fifo_priority}},
          {"travd-normals", {t.normals_cpu, t.normals_fifo_priority}},
          {"travd-label", {t.label_cpu, t.label_fifo_priority}},
          {"travd-fuse", {t.fuse_cpu, t.fuse_fifo_priority}}};
}

std::unique_ptr<DepthSource> checked_source(const TravdConfig& config) {
  auto source = make_depth_source(config);
  if (auto* replay = dynamic_cast<ReplayDepthSource*>(source.get())) {
    const TumSequence& sequence = replay->sequence();
    if (config.daemon.gravity == "replay" && config.pose.source != "replay" && !sequence.has_accelerometer()) {
      throw InputError(sequence.directory() + "/accelerometer.txt",
                       "missing, but daemon.gravity = \"replay\" and pose.source = \"" + config.pose.source +
                           "\" need gravity from it");
    }
    if (config.pose.source == "replay" && !sequence.has_poses()) {
      throw InputError(sequence.directory() + "/groundtruth.txt", "missing, but pose.source = \"replay\" needs it");
    }
  }
  return source;
}

// The window `travctl snapshot` shows: the shm window, else the UDP one.
std::pair<int, int> snapshot_window(const TravdConfig& c) {
  if (c.shm.enabled) return {c.shm.width_cells, c.shm.height_cells};
  if (c.udp.enabled) return {c.udp.width_cells, c.udp.height_cells};
  return {200, 200};
}

MapSummary initial_summary(std::pair<int, int> window) {
  MapSummary initial;
  initial.states.assign(static_cast<std::size_t>(window.first) * static_cast<std::size_t>(window.second),
                        static_cast<std::uint8_t>(CellState::kUnobserved));
  return initial;
}

NormalEstimator make_normal_estimator(const TravdConfig& config, const Intrinsics& intrinsics) {
  try {
    return NormalEstimator(config.normals, intrinsics);
  } catch (const std::invalid_argument& e) {
    throw InputError("[normals]", std::string("unusable for this camera: ") + e.what());
  }
}

}  // namespace

Daemon::Impl::Impl(const TravdConfig& c, std::string text, std::unique_ptr<DepthSource> depth_source)
    : config(c),
      config_text(std::move(text)),
      source(depth_source ? std::move(depth_source) : checked_source(c)),
      intrinsics(source->intrinsics()),
      pool(static_cast<std::size_t>(c.daemon.frame_pool_slots), intrinsics, max_columns_for(c)),
      normal_estimator(make_normal_estimator(c, intrinsics)),
      grid(c.grid),
      labeller(c.label, c.grid.cell_m),
      map(c.fuse, c.grid.cell_m),
      snapshot_width_cells(snapshot_window(c).first),
      snapshot_height_cells(snapshot_window(c).second),
      summary(initial_summary(snapshot_window(c))),
      placement(thread_requests(c.threads)) {
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  grid.reserve(pixels, max_columns_for(c));
  labeller.reserve(max_columns_for(c));
  drops.reserve(4 * pixels);
  truncated.reserve(4 * pixels);
  // 1024 tiles of 64 x 64 cells: an area of about 80 m x 80 m at 4 cm before
  // the map has to grow (the one allocation fusion may make).
  map.reserve_tiles(1024);

  pose_source = pose::make_pose_source(pose_config(c));
  no_pose_source = c.pose.source == "none";
  gravity_fallback_to_source = c.daemon.gravity_fallback == "kinect";
  if (c.daemon.gravity == "imu") can = std::make_unique<CanImuReader>(can_config(c));

  if (c.shm.enabled) {
    ShmWriterOptions options;
    options.mode = static_cast<mode_t>(c.shm.mode);
    shm = std::make_unique<ShmMapWriter>(c.shm.name, c.shm.width_cells, c.shm.height_cells, options);
  }
  if (c.udp.enabled) {
    udp::UdpSenderConfig u;
    u.host = c.udp.host;
    u.port = static_cast<std::uint16_t>(c.udp.port);
    u.decimation = static_cast<std::uint32_t>(c.udp.decimation);
    u.window_width_cells = static_cast<std::uint16_t>(c.udp.width_cells);
    u.window_height_cells = static_cast<std::uint16_t>(c.udp.height_cells);
    udp_sender = std::make_unique<udp::UdpMapSender>(u);
  }
  snapshot_states = summary.back().states;

  if (c.status.enabled) {
    StatusServerConfig s;
    s.socket_path = c.status.socket_path;
    s.socket_mode = static_cast<unsigned>(c.status.socket_mode);
    s.max_clients = c.status.max_clients;
    status_server = std::make_unique<StatusServer>(s);
  }
}

// ------------------------------------------------------------ stage plumbing

std::optional<std::uint16_t> Daemon::Impl::take_newest(IndexRing& ring, rt::Doorbell& bell, StageStats& s) {
  std::uint16_t index = 0;
  if (!ring.pop(index)) {
    bell.wait_for(kIdleWait);
    if (!ring.pop(index)) return std::nullopt;
  }
  // A fresh map beats a complete one: skip to the newest frame queued.
  std::uint16_t newer = 0;
  while (ring.pop(newer)) {
    pool.release(index);
    s.dropped.add();
    last_drop_ns.store(monotonic_now_ns(), std::memory_order_relaxed);
    index = newer;
  }
  return index;
}

void Daemon::Impl::hand_on(std::uint16_t index, IndexRing& ring, rt::Doorbell& bell) {
  // Cannot fail: every ring holds the whole pool.
  ring.push(index);
  bell.ring();
}

void Daemon::Impl::finish_stage(Stage stage, FrameSlot& slot, std::int64_t start_ns) {
  const std::int64_t end_ns = monotonic_now_ns();
  StageStats& s = stats[static_cast<std::size_t>(stage)];
  s.work.record(std::chrono::nanoseconds(end_ns - start_ns));
  s.frames.add();
  slot.stage_end_ns[static_cast<std::size_t>(stage)] = end_ns;
}

void Daemon::Impl::run_stage_thread(std::size_t slot, void (Impl::*loop)()) {
  placement.apply_to_current_thread(slot);
  (this->*loop)();
}

// ------------------------------------------------------------ acquire

void Daemon::Impl::pick_gravity(FrameSlot& slot) {
  // slot.gravity_cam holds what the source itself measured (replay file or
  // Kinect accelerometer); the IMU, when configured, takes precedence.
  slot.gravity_stale = false;
  if (can) {
    const GravityChoice choice = choose_gravity(can->gravity_lock_free(CanImuReader::monotonic_now_s()),
                                                slot.gravity_cam, gravity_fallback_to_source);
    slot.gravity_cam = choice.gravity_cam;
    slot.gravity_stale = choice.stale;
  } else if (!slot.gravity_cam) {
    slot.gravity_stale = true;
  }
  gravity_stale_now.store(slot.gravity_stale, std::memory_order_relaxed);
}

void Daemon::Impl::acquire_loop() {
  StageStats& s = stats[static_cast<std::size_t>(Stage::kAcquire)];
  constexpr int kNone = -1;
  int index = kNone;  // the slot being filled, kept across empty waits
  bool ended_logged = false;
  bool exhausted = false;  // in an episode of every slot in flight (counted once)
  while (!stop_requested.load(std::memory_order_relaxed)) {
    s.heartbeat.add();
    s.cpu_s.store(rt::current_thread_cpu_time_s(), std::memory_order_relaxed);
    if (index == kNone) {
      const auto claimed = pool.claim();
      if (!claimed) {
        // Every slot is in flight: the pipeline is behind. Wait for one
        // rather than spin; the driver drops frames meanwhile (it counts
        // them), this counts the episodes.
        if (!exhausted) pool_exhausted.add();
        exhausted = true;
        last_drop_ns.store(monotonic_now_ns(), std::memory_order_relaxed);
        std::this_thread::sleep_for(1ms);
        continue;
      }
      exhausted = false;
      index = *claimed;
    }
    const auto slot_index = static_cast<std::uint16_t>(index);
    FrameSlot& slot = pool.slot(slot_index);
    const NextResult result = source->next(slot, kIdleWait);
    if (result == NextResult::kNothing) continue;
    if (result == NextResult::kEnded) {
      if (!ended_logged) logs[0].post("source: %s ended; serving the last map, flagged input_stale", source->name());
      ended_logged = true;
      continue;
    }
    if (result == NextResult::kBadFrame) {
      bad_frames.add();
      logs[0].post("source: %s", source->error());
      continue;
    }
    const std::int64_t start_ns = slot.arrival_time_ns;
    slot.sequence = frames_acquired.get();
    frames_acquired.add();
    slot.degraded_bits = 0;
    pick_gravity(slot);
    last_arrival_ns.store(slot.arrival_time_ns, std::memory_order_relaxed);
    finish_stage(Stage::kAcquire, slot, start_ns);
    hand_on(slot_index, to_normals, normals_bell);
    index = kNone;
  }
  if (index != kNone) pool.release(static_cast<std::uint16_t>(index));
}

// ------------------------------------------------------------ normals

void Daemon::Impl::normals_loop() {
  StageStats& s = stats[static_cast<std::size_t>(Stage::kNormals)];
  while (!stop_requested.load(std::memory_order_relaxed)) {
    s.heartbeat.add();
    s.cpu_s.store(rt::current_thread_cpu_time_s(), std::memory_order_relaxed);
    const auto index = take_newest(to_normals, normals_bell, s);
    if (!index) continue;
    FrameSlot& slot = pool.slot(*index);
    const std::int64_t start_ns = monotonic_now_ns();
    std::size_t valid = 0;
    for (const float d : slot.depth.depth_m) valid += (d > 0.0f && std::isfinite(d)) ? 1u : 0u;
    slot.valid_depth_pixels = valid;
    if (static_cast<double>(valid) < kMinValidDepthFraction * static_cast<double>(slot.depth.depth_m.size())) {
      slot.degraded_bits |= TRAVD_SHM_DEGRADED_TRUNCATED_VIEW;
    }
    normal_estimator.compute(slot.depth, slot.normals);
    finish_stage(Stage::kNormals, slot, start_ns);
    hand_on(*index, to_label, label_bell);
  }
}

// ------------------------------------------------------------ grid + labels

void Daemon::Impl::label_loop() {
  StageStats& s = stats[static_cast<std::size_t>(Stage::kLabel)];
  while (!stop_requested.load(std::memory_order_relaxed)) {
    s.heartbeat.add();
    s.cpu_s.store(rt::current_thread_cpu_time_s(), std::memory_order_relaxed);
    const auto index = take_newest(to_label, label_bell, s);
    if (!index) continue;
    FrameSlot& slot = pool.slot(*index);
    const std::int64_t start_ns = monotonic_now_ns();
    pose::PoseQuery query;
    query.capture_time_s = static_cast<double>(slot.capture_time_ns) * 1e-9;
    query.gravity_cam = slot.gravity_cam;
    query.ground_truth_camera_to_map = slot.ground_truth;
    const pose::PoseEstimate pose = pose_source->lookup(query);
    if (!pose.usable()) {
      // No pose, no map update: a frame in the wrong place is worse than none.
      frames_without_pose.add();
      if (!slot.gravity_cam) frames_without_gravity.add();
      pool.release(*index);
      continue;
    }
    slot.camera_to_map = pose.camera_to_map;
    // Without a pose the map is the camera's gravity-aligned frame; lifting it
    // by the mount height puts the floor at z = 0, as with the other sources.
    if (no_pose_source) slot.camera_to_map.translation().z() += config.pose.camera_z_m;
    slot.pose_reliable = pose.status == pose::PoseStatus::kGood && !slot.gravity_stale;
    if (!slot.pose_reliable) {
      frames_unreliable_pose.add();
      slot.degraded_bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
    }
    const NormalImage& normals = slot.normals;
    grid.build(normals.points_m, normals.normals, slot.camera_to_map);
    if (labeller.config().detect_drops) {
      find_drop_edges(normals, slot.camera_to_map, grid.cell_m(), config.label.max_step_m,
                      config.normals.discontinuity_jump_m_at_1m, drops);
    }
    if (labeller.config().distrust_truncated_columns) {
      find_truncated_columns(normals, slot.camera_to_map, grid.cell_m(), truncated);
    }
    labeller.label(grid, slot.camera_to_map.translation(), slot.labels, drops, truncated);
    finish_stage(Stage::kLabel, slot, start_ns);
    hand_on(*index, to_fuse, fuse_bell);
  }
}

// ------------------------------------------------------------ fuse + publish

std::uint32_t Daemon::Impl::current_degraded_bits(std::int64_t now_ns) const {
  std::uint32_t bits = 0;
  const auto stale_ns = static_cast<std::int64_t>(config.daemon.input_stale_s * 1e9);
  if (now_ns - last_arrival_ns.load(std::memory_order_relaxed) > stale_ns || !source->streaming()) {
    bits |= TRAVD_SHM_DEGRADED_INPUT_STALE;
  }
  if (now_ns - last_drop_ns.load(std::memory_order_relaxed) < kOverrunWindowNs) bits |= TRAVD_SHM_DEGRADED_OVERRUN;
  if (gravity_stale_now.load(std::memory_order_relaxed)) bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
  // Also without new depth frames: a republished map must say when the IMU went silent.
  if (can && CanImuReader::monotonic_now_s() - can->last_gravity_message_s() > config.can.stale_after_s) {
    bits |= TRAVD_SHM_DEGRADED_POSE_UNRELIABLE;
  }
  return bits;
}

void Daemon::Impl::fill_summary(std::int64_t now_ns, const Eigen::Vector3d& camera_position_m,
                                std::int64_t capture_ns, std::uint32_t bits) {
  MapSummary& out = summary.back();
  out.map_sequence = map_sequence;
  out.observed_cells = map.observed_cells();
  out.capture_time_ns = capture_ns;
  out.publish_time_ns = now_ns;
  out.degraded_bits = bits;
  out.camera_position_m = camera_position_m;
  if (udp_sender) out.udp = udp_sender->counters();
  if (now_ns - last_snapshot_ns >= kSnapshotPeriodNs) {
    // The cell states for `travctl snapshot`, at a few Hz: a pass over the
    // window costs about as much as fusing a frame.
    last_snapshot_ns = now_ns;
    const WindowPlacement window =
        place_window(map.cell_m(), camera_position_m.head<2>(), static_cast<std::uint16_t>(snapshot_width_cells),
                          static_cast<std::uint16_t>(snapshot_height_cells));
    snapshot_min_ix = window.min_ix;
    snapshot_min_iy = window.min_iy;
    std::size_t k = 0;
    for (int row = 0; row < snapshot_height_cells; ++row) {
      for (int column = 0; column < snapshot_width_cells; ++column) {
        snapshot_states[k++] = static_cast<std::uint8_t>(map.state(window.min_ix + column, window.min_iy + row));
      }
    }
  }
  // The triple buffer's slots rotate, so the back slot may hold an older
  // window: copy the current one in (a memcpy of the preallocated window).
  out.window_min_ix = snapshot_min_ix;
  out.window_min_iy = snapshot_min_iy;
  std::copy(snapshot_states.begin(), snapshot_states.end(), out.states.begin());
  summary.publish();
}

void Daemon::Impl::publish(const FrameSlot* slot, std::int64_t now_ns) {
  std::uint32_t bits = current_degraded_bits(now_ns);
  std::int64_t capture_ns = last_publish_capture_ns;
  if (slot != nullptr) {
    bits |= slot->degraded_bits;
    last_frame_bits = slot->degraded_bits;
    capture_ns = slot->capture_time_ns;
    last_camera_position_m = slot->camera_to_map.translation();
    last_camera_orientation = Eigen::Quaterniond(slot->camera_to_map.rotation());
  } else {
    bits |= last_frame_bits & TRAVD_SHM_DEGRADED_TRUNCATED_VIEW;
  }
  RobotPose robot;
  robot.position_m = last_camera_position_m;
  robot.orientation = last_camera_orientation;
  ++map_sequence;
  try {
    if (shm) {
      shm->publish(map, robot.position_m.x(), robot.position_m.y(), robot, static_cast<std::uint64_t>(capture_ns),
                   bits);
    }
  } catch (const std::exception& e) {
    // Only a non-finite or absurd camera position gets here; the previous map stays.
    publish_errors.add();
    logs[3].post("shm: map %llu not published: %s", static_cast<unsigned long long>(map_sequence), e.what());
  }
  if (udp_sender) {
    udp_sender->publish(map, robot.position_m.head<2>(), static_cast<std::uint64_t>(capture_ns), bits, map_sequence);
  }
  last_publish_capture_ns = capture_ns;
  published_degraded_bits.store(bits, std::memory_order_relaxed);
  maps_published.add();
  fill_summary(now_ns, robot.position_m, capture_ns, bits);
  if (!have_published) {
    have_published = true;
    first_map_published.store(true, std::memory_order_release);
  }
}

void Daemon::Impl::fuse_loop() {
  StageStats& s = stats[static_cast<std::size_t>(Stage::kFuse)];
  std::int64_t last_publish_ns = 0;
  while (!stop_requested.load(std::memory_order_relaxed)) {
    s.heartbeat.add();
    s.cpu_s.store(rt::current_thread_cpu_time_s(), std::memory_order_relaxed);
    const auto index = take_newest(to_fuse, fuse_bell, s);
    const std::int64_t now_ns = monotonic_now_ns();
    if (!index) {
      // No frame: keep the controllers' view honest. Once input is stale the
      // last map is republished with the reason, so a reader sees it at once
      // (and sees the daemon alive) instead of guessing from the map's age.
      if (have_published && (current_degraded_bits(now_ns) & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0 &&
          now_ns - last_publish_ns >= kIdleWait.count()) {
        publish(nullptr, now_ns);
        republished_stale.add();
        last_publish_ns = now_ns;
      }
      continue;
    }
    FrameSlot& slot = pool.slot(*index);
    map.integrate(slot.labels);
    frames_fused.add();
    publish(&slot, now_ns);
    last_publish_ns = now_ns;
    const std::int64_t published_ns = monotonic_now_ns();
    arrival_to_publish.record(std::chrono::nanoseconds(published_ns - slot.arrival_time_ns));
    finish_stage(Stage::kFuse, slot, now_ns);
    pool.release(*index);
  }
}

// ------------------------------------------------------------ housekeeping

nlohmann::json Daemon::Impl::status_document() const {
  const std::int64_t now_ns = monotonic_now_ns();
  nlohmann::json doc;
  doc["uptime_s"] = static_cast<double>(now_ns - started_ns) * 1e-9;
  doc["state"] = stopped ? "stopping" : (first_map_published.load() ? "running" : "starting");
  const std::uint32_t bits = published_degraded_bits.load(std::memory_order_relaxed);
  doc["degraded"] = {{"bits", bits}, {"reasons", degraded_reasons(bits)}};
  // Frames a stage skipped for a newer one. Episodes of a full pool are
  // counted apart: the frames lost then never reached the daemon (the
  // driver drops them and counts them in source/kinect).
  std::uint64_t dropped = 0;
  for (const StageStats& st : stats) dropped += st.dropped.get();
  doc["frames"] = {{"acquired", frames_acquired.get()},
                   {"processed", frames_fused.get()},
                   {"published", maps_published.get()},
                   {"republished_stale", republished_stale.get()},
                   {"dropped", dropped},
                   {"pool_exhausted", pool_exhausted.get()},
                   {"bad_frames", bad_frames.get()},
                   {"without_pose", frames_without_pose.get()},
                   {"without_gravity", frames_without_gravity.get()},
                   {"unreliable_pose", frames_unreliable_pose.get()},
                   {"rate_hz", rate_hz},
                   {"in_flight", pool.in_flight()},
                   {"pool_slots", pool.size()}};
  nlohmann::json stages = nlohmann::json::object();
  for (std::size_t i = 0; i < kStageCount; ++i) {
    nlohmann::json stage = histogram_json(stats[i].work);
    stage["dropped"] = stats[i].dropped.get();
    stage["cpu_s"] = stats[i].cpu_s.load(std::memory_order_relaxed);
    if (const rt::PlacementResult* placed = placement.result(i)) {
      stage["pinned"] = placed->pinned;
      stage["fifo"] = placed->fifo;
    }
    stages[to_string(static_cast<Stage>(i))] = stage;
  }
  doc["stages"] = stages;
  doc["latency"] = {{"arrival_to_publish", histogram_json(arrival_to_publish)}};
  doc["source"] = source->status();
  if (source->name() == std::string_view("kinect")) doc["kinect"] = doc["source"];

  nlohmann::json gravity = {{"source", config.daemon.gravity},
                            {"fallback", config.daemon.gravity_fallback},
                            {"stale", gravity_stale_now.load(std::memory_order_relaxed)}};
  if (can) {
    const double now_s = CanImuReader::monotonic_now_s();
    const CanImuStatus imu = can->status(now_s);
    gravity["imu"] = {{"source", to_string(imu.gravity.source)},
                      {"stale", imu.gravity.stale},
                      {"age_s", std::isfinite(imu.gravity.age_s) ? nlohmann::json(imu.gravity.age_s) : nullptr}};
    if (imu.gravity.gravity_cam_mps2.allFinite()) {
      gravity["imu"]["gravity_cam_mps2"] = {imu.gravity.gravity_cam_mps2.x(), imu.gravity.gravity_cam_mps2.y(),
                                            imu.gravity.gravity_cam_mps2.z()};
    }
    // libsocketcan asks over netlink (and on vcan prints a line per query),
    // so the controller state is refreshed every few seconds, not per status.
    const std::int64_t query_ns = monotonic_now_ns();
    if (query_ns - controller_queried_ns >= kControllerQueryPeriodNs) {
      controller_cache = can->controller();
      controller_queried_ns = query_ns;
    }
    const CanControllerDiagnostics& controller = controller_cache;
    nlohmann::json classes = nlohmann::json::object();
    for (std::size_t k = 0; k < kCanErrorClassCount; ++k) {
      classes[travd::to_string(static_cast<CanErrorClass>(k))] = imu.error_frames.by_class[k];
    }
    doc["can"] = {{"interface", config.can.interface},
                  {"controller_state", travd::to_string(controller.state)},
                  {"tx_error_count", controller.error_counters_available ? nlohmann::json(controller.tx_error_count)
                                                                         : nullptr},
                  {"rx_error_count", controller.error_counters_available ? nlohmann::json(controller.rx_error_count)
                                                                         : nullptr},
                  {"frames_received", imu.socket.frames_received},
                  {"short_reads", imu.socket.short_reads},
                  {"read_errors", imu.socket.read_errors},
                  {"kernel_dropped_frames", imu.socket.kernel_dropped_frames},
                  {"last_errno", imu.socket.last_errno},
                  {"error_frames", imu.error_frames.error_frames},
                  {"error_frames_by_class", classes},
                  {"acceleration_frames", imu.decoder.acceleration_frames},
                  {"quaternion_frames", imu.decoder.quaternion_frames},
                  {"sample_time_frames", imu.decoder.sample_time_frames},
                  {"status_word_frames", imu.decoder.status_word_frames},
                  {"malformed_frames", imu.decoder.malformed_frames},
                  {"unknown_id_frames", imu.decoder.unknown_id_frames}};
  }
  doc["gravity"] = gravity;

  const pose::PoseSourceCounters p = pose_source->counters();
  nlohmann::json reasons = nlohmann::json::object();
  for (std::size_t k = 0; k < pose::kPoseReasonCount; ++k) {
    if (p.by_reason[k] > 0) reasons[pose::to_string(static_cast<pose::PoseReason>(k))] = p.by_reason[k];
  }
  doc["pose"] = {{"source", pose_source->name()},
                 {"lookups", p.lookups},
                 {"good", p.good},
                 {"unreliable", p.unreliable},
                 {"unavailable", p.unavailable},
                 {"reasons", reasons}};
  if (p.has_odometry) {
    doc["pose"]["odometry"] = {{"datagrams", p.receiver.datagrams}, {"accepted", p.receiver.accepted},
                               {"out_of_order", p.receiver.out_of_order}, {"duplicates", p.receiver.duplicates},
                               {"crc_failures", p.receiver.crc_failures}, {"bad_length", p.receiver.bad_length}};
  }
  return doc;
}

void Daemon::Impl::print_logs() {
  for (std::size_t i = 0; i < kStageCount; ++i) {
    logs[i].drain([&](const char* text) { std::fprintf(stderr, "travd: %s\n", text); });
  }
}

void Daemon::Impl::log_counter_changes(const MapSummary& latest) {
  // Steady-state faults are counted by the thread that meets them and logged
  // here, once per new kind, so a flapping link cannot flood the journal.
  if (udp_sender) {
    const udp::UdpSenderCounters& u = latest.udp;
    const std::uint64_t errors =
        u.errors_would_block + u.errors_refused + u.errors_no_buffer + u.errors_unreachable + u.errors_other;
    if (errors > logged_udp_errors && u.last_errno != logged_udp_errno) {
      std::fprintf(stderr, "travd: udp: sending to %s fails: %s (errno %d); counting, not logging it again\n",
                   udp_sender->destination().c_str(), std::strerror(u.last_errno), u.last_errno);
      logged_udp_errno = u.last_errno;
    }
    logged_udp_errors = errors;
  }
  // A live camera's connection state (a replay reports its end itself).
  const nlohmann::json source_status = source->status();
  if (source_status.contains("state")) {
    const std::string state = source_status["state"].get<std::string>();
    if (state != logged_source_state) {
      const std::string fault = source_status.value("last_fault", "none");
      std::fprintf(stderr, "travd: %s: %s%s%s\n", source->name(), state.c_str(),
                   fault != "none" && state != "streaming" ? ", last fault: " : "",
                   fault != "none" && state != "streaming" ? fault.c_str() : "");
      logged_source_state = state;
    }
  }
  const bool gravity_stale = gravity_stale_now.load(std::memory_order_relaxed);
  if (gravity_stale != logged_gravity_stale && frames_acquired.get() > 0) {
    std::fprintf(stderr, gravity_stale ? "travd: gravity: %s stale%s; map flagged pose_unreliable\n"
                                       : "travd: gravity: %s fresh again%s\n",
                 config.daemon.gravity.c_str(),
                 gravity_stale && config.daemon.gravity_fallback == "kinect" ? ", using the Kinect accelerometer" : "");
    logged_gravity_stale = gravity_stale;
  }
  if (can) {
    const CanImuStatus imu = can->status(CanImuReader::monotonic_now_s());
    const std::uint64_t errors = imu.socket.read_errors + imu.error_frames.error_frames;
    if (errors > logged_can_errors && logged_can_errors == 0) {
      std::fprintf(stderr, "travd: can: %s: %llu read errors (last errno %d), %llu error frames; counting\n",
                   config.can.interface.c_str(), static_cast<unsigned long long>(imu.socket.read_errors),
                   imu.socket.last_errno, static_cast<unsigned long long>(imu.error_frames.error_frames));
    }
    logged_can_errors = errors;
  }
}

// ------------------------------------------------------------ FramePool

FramePool::FramePool(std::size_t slots, const Intrinsics& intrinsics, std::size_t max_columns)
    : owners_(std::make_unique<Owner[]>(slots)) {
  if (slots == 0 || slots > kRingCapacity) throw std::invalid_argument("FramePool: 1..64 slots");
  slots_.reserve(slots);
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  for (std::size_t i = 0; i < slots; ++i) {
    auto slot = std::make_unique<FrameSlot>();
    slot->depth.resize(intrinsics.width_px, intrinsics.height_px);
    slot->normals.resize(intrinsics.width_px, intrinsics.height_px);
    slot->labels.reserve(std::max(max_columns, pixels / 4));
    slots_.push_back(std::move(slot));
  }
}

std::optional<std::uint16_t> FramePool::claim() {
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    const std::size_t i = (next_ + k) % slots_.size();
    if (!owners_[i].busy.exchange(true, std::memory_order_acquire)) {
      next_ = i + 1;
      return static_cast<std::uint16_t>(i);
    }
  }
  return std::nullopt;
}

void FramePool::release(std::uint16_t index) { owners_[index].busy.store(false, std::memory_order_release); }

std::size_t FramePool::in_flight() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < slots_.size(); ++i) n += owners_[i].busy.load(std::memory_order_relaxed) ? 1u : 0u;
  return n;
}

// ------------------------------------------------------------ Daemon

Daemon::Daemon(const TravdConfig& config, std::string config_text)
    : impl_(std::make_unique<Impl>(config, std::move(config_text), nullptr)) {}

Daemon::Daemon(const TravdConfig& config, std::string config_text, std::unique_ptr<DepthSource> source)
    : impl_(std::make_unique<Impl>(config, std::move(config_text), std::move(source))) {}

Daemon::~Daemon() { stop(); }

void Daemon::start() {
  Impl& d = *impl_;
  if (d.started) throw std::logic_error("Daemon::start: already started");
  d.started = true;
  d.started_ns = monotonic_now_ns();
  d.rate_window_start_ns = d.started_ns;
  // Sensors first: their start-up errors (a bad fakenect dump, the odometry
  // socket) must stop the daemon before any output claims to serve a map.
  d.source->start();
  d.pose_source->start();
  if (d.can) d.can_thread = std::jthread([&d](std::stop_token stop) { d.can->run(stop); });
  if (d.status_server) {
    d.published_status.publish(std::make_shared<const nlohmann::json>(d.status_document()));
    d.status_server->set_config_text(d.config_text);
    d.status_server->set_status_provider([&d] {
      const auto latest = d.published_status.latest();
      return latest ? *latest : nlohmann::json::object();
    });
    d.status_server->set_snapshot_provider([&d]() -> std::optional<CellStateSnapshot> {
      const auto latest = d.published_cells.latest();
      if (!latest) return std::nullopt;
      return *latest;
    });
    d.status_server->start();
  }
  d.threads[0] = std::thread([&d] { d.run_stage_thread(0, &Impl::acquire_loop); });
  d.threads[1] = std::thread([&d] { d.run_stage_thread(1, &Impl::normals_loop); });
  d.threads[2] = std::thread([&d] { d.run_stage_thread(2, &Impl::label_loop); });
  d.threads[3] = std::thread([&d] { d.run_stage_thread(3, &Impl::fuse_loop); });
}

HousekeepingResult Daemon::housekeeping() {
  Impl& d = *impl_;
  HousekeepingResult result;
  d.print_logs();
  if (!d.placement_reported && d.placement.all_recorded()) {
    d.placement_reported = true;
    if (const std::string line = d.placement.summary_line(); !line.empty()) std::fprintf(stderr, "%s\n", line.c_str());
  }
  // One latest() per call: the reference stays valid until the next one.
  const MapSummary& summary = d.summary.latest();
  d.log_counter_changes(summary);

  const std::int64_t now_ns = monotonic_now_ns();
  if (now_ns - d.rate_window_start_ns >= 1'000'000'000) {
    const std::uint64_t fused = d.frames_fused.get();
    d.rate_hz = static_cast<double>(fused - d.rate_window_start_published) /
                (static_cast<double>(now_ns - d.rate_window_start_ns) * 1e-9);
    d.rate_window_start_ns = now_ns;
    d.rate_window_start_published = fused;
  }

  // Progress: every stage thread went round its loop since the last report.
  bool all_moved = true;
  for (std::size_t i = 0; i < kStageCount; ++i) all_moved &= d.stats[i].heartbeat.get() > d.heartbeat_baseline[i];
  if (all_moved) {
    for (std::size_t i = 0; i < kStageCount; ++i) d.heartbeat_baseline[i] = d.stats[i].heartbeat.get();
  }
  result.progress = all_moved;

  nlohmann::json doc = d.status_document();
  std::array<std::size_t, 4> per_state{};
  for (const std::uint8_t state : summary.states) ++per_state[std::min<std::size_t>(state, 3)];
  doc["map"] = {{"map_sequence", summary.map_sequence},
                {"observed_cells", summary.observed_cells},
                {"cell_m", d.map.cell_m()},
                {"window_cells", {d.snapshot_width_cells, d.snapshot_height_cells}},
                {"unobserved", per_state[0]},
                {"unknown", per_state[1]},
                {"traversable", per_state[2]},
                {"non_traversable", per_state[3]},
                {"camera_position_m",
                 {summary.camera_position_m.x(), summary.camera_position_m.y(), summary.camera_position_m.z()}},
                {"age_s", summary.map_sequence > 0 ? nlohmann::json(static_cast<double>(now_ns - summary.capture_time_ns) * 1e-9)
                                                   : nullptr}};
  // (The writer's own counters belong to the fuse thread; the summary is the
  // hand-over of its map sequence.)
  if (d.shm) {
    doc["shm"] = {{"name", d.shm->name()}, {"map_sequence", summary.map_sequence}, {"size_bytes", d.shm->size_bytes()}};
  }
  if (d.udp_sender) {
    const udp::UdpSenderCounters& u = summary.udp;
    doc["udp"] = {{"destination", d.udp_sender->destination()},
                  {"datagrams_per_update", d.udp_sender->datagrams_per_update()},
                  {"updates_offered", u.updates_offered},
                  {"updates_decimated", u.updates_decimated},
                  {"updates_sent", u.updates_sent},
                  {"updates_dropped", u.updates_dropped},
                  {"datagrams_sent", u.datagrams_sent},
                  {"errors_would_block", u.errors_would_block},
                  {"errors_refused", u.errors_refused},
                  {"errors_no_buffer", u.errors_no_buffer},
                  {"errors_unreachable", u.errors_unreachable},
                  {"errors_other", u.errors_other},
                  {"last_errno", u.last_errno}};
  }
  std::uint64_t log_lines_lost = 0;
  for (const EventLog& log : d.logs) log_lines_lost += log.lost();
  doc["log_lines_lost"] = log_lines_lost;

  result.first_map_published = d.first_map_published.load(std::memory_order_acquire);
  result.degraded_bits = d.published_degraded_bits.load(std::memory_order_relaxed);
  char line[200];
  std::string reasons;
  for (const std::string& r : degraded_reasons(result.degraded_bits)) reasons += (reasons.empty() ? "" : ",") + r;
  std::snprintf(line, sizeof line, "%s: %.1f frames/s, map %llu, %zu traversable / %zu blocked cells in window%s%s",
                result.first_map_published ? "serving" : "starting", d.rate_hz,
                static_cast<unsigned long long>(summary.map_sequence), per_state[2], per_state[3],
                reasons.empty() ? "" : "; degraded: ", reasons.c_str());
  result.status_line = line;

  if (d.status_server) {
    d.published_status.publish(std::make_shared<const nlohmann::json>(std::move(doc)));
    if (summary.map_sequence != d.snapshot_sequence) {
      d.snapshot_sequence = summary.map_sequence;
      auto cells = std::make_shared<CellStateSnapshot>();
      cells->width_cells = d.snapshot_width_cells;
      cells->height_cells = d.snapshot_height_cells;
      cells->cell_states = summary.states;
      cells->extra = {{"cell_m", d.map.cell_m()},
                      {"origin_x_m", summary.window_min_ix * d.map.cell_m()},
                      {"origin_y_m", summary.window_min_iy * d.map.cell_m()},
                      {"map_sequence", summary.map_sequence}};
      d.published_cells.publish(std::move(cells));
    }
  }
  return result;
}

void Daemon::stop() {
  Impl& d = *impl_;
  if (!d.started || d.stopped) return;
  d.stopped = true;
  d.stop_requested.store(true);
  d.normals_bell.ring();
  d.label_bell.ring();
  d.fuse_bell.ring();
  for (std::thread& t : d.threads) {
    if (t.joinable()) t.join();
  }
  d.source->stop();
  d.pose_source->stop();
  if (d.can_thread.joinable()) {
    d.can_thread.request_stop();
    d.can_thread.join();
  }
  d.print_logs();
  if (d.status_server) d.status_server->stop();
  // The destructor marks the map WRITER_STOPPED and unlinks the name: a
  // controller still mapping it sees a consistent, explicitly frozen map.
  d.shm.reset();
}

nlohmann::json Daemon::status() const { return impl_->status_document(); }

}  // namespace travd::daemon
