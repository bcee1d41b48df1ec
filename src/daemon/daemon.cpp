// The daemon's assembly: builds the sources, the stages and the outputs from
// the config, starts and stops the threads, and runs housekeeping (logs,
// status document, snapshot, watchdog progress). The stage loops are in
// acquire_stage, normals_stage, label_stage and fuse_stage; what they share in
// pipeline_state; the status document in status_document.
#include "daemon/daemon.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

#include "acquire/can_imu.hpp"
#include "core/error.hpp"
#include "daemon/acquire_stage.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/fuse_stage.hpp"
#include "daemon/label_stage.hpp"
#include "daemon/normals_stage.hpp"
#include "daemon/pipeline_state.hpp"
#include "daemon/pose_trail.hpp"
#include "daemon/status_document.hpp"
#include "pose/pose_source.hpp"
#include "rt/thread_placement.hpp"
#include "shm/shm_map.hpp"
#include "status/status_server.hpp"
#include "udp/udp_map.hpp"

namespace travd::daemon {
namespace {

// The CAN controller's state (netlink) is queried at most this often.
constexpr std::int64_t kControllerQueryPeriodNs = 5'000'000'000;

// An output the config enables, built from its own config struct; else none.
template <typename Output, typename Config, bool kOn>
std::unique_ptr<Output> make_enabled(const Switchable<Config, kOn>& config) {
  return config.enabled ? std::make_unique<Output>(static_cast<const Config&>(config)) : nullptr;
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
    if (config.daemon.gravity == GravitySourceKind::kReplay && config.pose.source != pose::PoseSourceKind::kReplay &&
        !sequence.has_accelerometer()) {
      throw InputError(sequence.directory() + "/accelerometer.txt",
                       "missing, but daemon.gravity = \"replay\" and pose.source = \"" +
                           std::string(name_of(config.pose.source)) + "\" need gravity from it");
    }
    if (config.pose.source == pose::PoseSourceKind::kReplay && !sequence.has_poses()) {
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

}  // namespace

// ------------------------------------------------------------ state

struct Daemon::Impl {
  Impl(const TravdConfig& c, std::string text, std::unique_ptr<DepthSource> depth_source);

  nlohmann::json build_status();
  void print_logs();
  void log_changes(const MapSummary& latest);

  // Built at start, read-only afterwards.
  TravdConfig config;
  std::string config_text;
  std::unique_ptr<DepthSource> source;
  std::unique_ptr<CanImuReader> can;
  std::unique_ptr<pose::PoseSource> pose_source;

  // The pipeline: shared state and one object per stage thread.
  PipelineState pipeline;
  AcquireStage acquire;
  NormalsStage normals;
  LabelStage label;
  FuseStage fuse;

  rt::ThreadPlacementReport placement;
  std::array<std::thread, kStageCount> threads;
  std::jthread can_thread;
  std::unique_ptr<StatusServer> status_server;
  bool started = false;
  bool stopped = false;

  // Housekeeping thread state.
  std::array<std::uint64_t, kStageCount> heartbeat_baseline{};
  std::int64_t started_ns = 0;
  std::int64_t rate_window_start_ns = 0;
  std::uint64_t rate_window_start_fused = 0;
  double rate_hz = 0.0;
  bool placement_reported = false;
  std::uint64_t logged_udp_errors = 0;
  int logged_udp_errno = 0;
  std::string logged_source_state;
  std::uint64_t logged_can_errors = 0;
  bool logged_gravity_stale = false;
  GravityVerdict logged_gravity_verdict = GravityVerdict::kPlausible;
  MapSummary latest_map;          // copies of the stage threads' latest summaries
  GravityReport latest_gravity;
  CanControllerDiagnostics controller_cache;
  std::int64_t controller_queried_ns = std::numeric_limits<std::int64_t>::min() / 2;
  PublishedSnapshot<nlohmann::json> published_status;
  PublishedSnapshot<CellStateSnapshot> published_cells;
  // The robot's recent path for the snapshot picture: about 20 m at one
  // point per 4 cm cell, kept on this thread.
  PoseTrail trail{512, 0.04};
  std::uint64_t snapshot_sequence = 0;
};

Daemon::Impl::Impl(const TravdConfig& c, std::string text, std::unique_ptr<DepthSource> depth_source)
    : config(c),
      config_text(std::move(text)),
      source(depth_source ? std::move(depth_source) : checked_source(c)),
      can(c.daemon.gravity == GravitySourceKind::kImu ? std::make_unique<CanImuReader>(c.can) : nullptr),
      pose_source(pose::make_pose_source(c.pose, source->intrinsics(), c.odometry)),
      pipeline(static_cast<std::size_t>(c.daemon.frame_pool_slots), source->intrinsics(),
               max_columns_per_frame(c.normals, c.grid),
               c.replay.pacing == ReplayPacing::kFast && c.daemon.source == DepthSourceKind::kReplay
                   ? QueuePolicy::kEvery
                   : QueuePolicy::kNewest),
      acquire(*source, can.get(), c.daemon.gravity_fallback == GravityFallback::kKinect, c.pose.mount_limits),
      normals(c.normals, source->intrinsics()),
      label(engine_config(c), source->intrinsics(), *pose_source, c.pose.source,
            c.pose.source == pose::PoseSourceKind::kNone ? c.pose.mount.camera_z_m : 0.0),
      fuse(engine_config(c), make_enabled<ShmMapWriter>(c.shm), make_enabled<udp::UdpMapSender>(c.udp),
           snapshot_window(c).first, snapshot_window(c).second,
           DegradedInputs{source.get(), can.get(), c.daemon.input_stale_s, c.can.gravity.stale_after_s}),
      placement(thread_requests(c.threads)),
      status_server(make_enabled<StatusServer>(c.status)),
      latest_map(fuse.summary.latest()) {}

// ------------------------------------------------------------ housekeeping

nlohmann::json Daemon::Impl::build_status() {
  latest_map = fuse.summary.latest();
  latest_gravity = acquire.gravity_report.latest();
  const std::int64_t now_ns = monotonic_now_ns();
  if (can && now_ns - controller_queried_ns >= kControllerQueryPeriodNs) {
    // libsocketcan asks over netlink (and on vcan prints a line per query),
    // so the controller state is refreshed every few seconds, not per status.
    controller_cache = can->controller();
    controller_queried_ns = now_ns;
  }
  const char* state = stopped ? "stopping" : (pipeline.first_map_published.load() ? "running" : "starting");
  return daemon::build_status(StatusInputs{config, pipeline, *source, can.get(), controller_cache, *pose_source, placement,
                                   fuse, latest_map, latest_gravity, config.pose.mount_limits, now_ns,
                                   static_cast<double>(now_ns - started_ns) * 1e-9, state, rate_hz});
}

void Daemon::Impl::print_logs() {
  for (rt::EventLog& log : pipeline.logs) {
    log.drain([&](const char* text) { std::fprintf(stderr, "travd: %s\n", text); });
  }
}

void Daemon::Impl::log_changes(const MapSummary& latest) {
  // Steady-state faults are counted by the thread that meets them and logged
  // here, once per new kind, so a flapping link cannot flood the journal.
  if (const udp::UdpMapSender* sender = fuse.udp_sender()) {
    const udp::UdpSenderCounters& u = latest.udp;
    const std::uint64_t errors =
        u.errors_would_block + u.errors_refused + u.errors_no_buffer + u.errors_unreachable + u.errors_other;
    if (errors > logged_udp_errors && u.last_errno != logged_udp_errno) {
      std::fprintf(stderr, "travd: udp: sending to %s fails: %s (errno %d); counting, not logging it again\n",
                   sender->destination().c_str(), std::strerror(u.last_errno), u.last_errno);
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
      const bool say_fault = fault != "none" && state != "streaming";
      std::fprintf(stderr, "travd: %s: %s%s%s\n", source->name(), state.c_str(), say_fault ? ", last fault: " : "",
                   say_fault ? fault.c_str() : "");
      logged_source_state = state;
    }
  }
  const GravityReport& g = latest_gravity;
  const bool refused = g.present && !g.check.plausible();  // logged below instead
  const bool gravity_stale = pipeline.gravity_stale_now.load(std::memory_order_relaxed);
  if (gravity_stale != logged_gravity_stale && pipeline.counters.acquired.get() > 0 && !refused) {
    const bool fallback = config.daemon.gravity_fallback == GravityFallback::kKinect;
    std::fprintf(stderr, gravity_stale ? "travd: gravity: %s stale%s; map flagged pose_unreliable\n"
                                       : "travd: gravity: %s fresh again%s\n",
                 std::string(name_of(config.daemon.gravity)).c_str(),
                 gravity_stale && fallback ? ", using the Kinect accelerometer" : "");
    logged_gravity_stale = gravity_stale;
  }
  const GravityVerdict verdict = g.present ? g.check.verdict : GravityVerdict::kPlausible;
  if (verdict != logged_gravity_verdict) {
    if (verdict == GravityVerdict::kPlausible) {
      std::fprintf(stderr, "travd: gravity: plausible again for the mount\n");
    } else {
      const MountLimits limits = config.pose.mount_limits;
      std::fprintf(stderr,
                   "travd: gravity: (%.2f, %.2f, %.2f) m/s^2 from %s implies the camera %s (pitched %.1f deg down, "
                   "rolled %.1f deg; the mount allows %.0f..%.0f deg down, roll <= %.0f deg): not used, map flagged "
                   "pose_unreliable; check the axes_in_camera keys\n",
                   g.gravity_cam.x(), g.gravity_cam.y(), g.gravity_cam.z(),
                   gravity_origin_name(g.origin, source->name()).c_str(), to_string(verdict),
                   g.check.tilt.pitch_down_deg, g.check.tilt.roll_deg, limits.camera_pitch_down_min_deg,
                   limits.camera_pitch_down_max_deg, limits.camera_roll_max_deg);
    }
    logged_gravity_verdict = verdict;
  }
  if (can) {
    const CanImuStatus imu = can->status(CanImuReader::monotonic_now_s());
    const std::uint64_t errors = imu.socket.read_errors + imu.error_frames.error_frames;
    if (errors > logged_can_errors && logged_can_errors == 0) {
      std::fprintf(stderr, "travd: can: %s: %llu read errors (last errno %d), %llu error frames; counting\n",
                   config.can.interface_name.c_str(), static_cast<unsigned long long>(imu.socket.read_errors),
                   imu.socket.last_errno, static_cast<unsigned long long>(imu.error_frames.error_frames));
    }
    logged_can_errors = errors;
  }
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
    d.published_status.publish(std::make_shared<const nlohmann::json>(d.build_status()));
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
  const auto launch = [&d](std::size_t slot, auto&& loop) {
    d.threads[slot] = std::thread([&d, slot, loop] {
      d.placement.apply_to_current_thread(slot);
      loop();
    });
  };
  launch(0, [&d] { d.acquire.run(d.pipeline); });
  launch(1, [&d] { d.normals.run(d.pipeline); });
  launch(2, [&d] { d.label.run(d.pipeline); });
  launch(3, [&d] { d.fuse.run(d.pipeline); });
}

HousekeepingResult Daemon::housekeeping() {
  Impl& d = *impl_;
  HousekeepingResult result;
  d.print_logs();
  if (!d.placement_reported && d.placement.all_recorded()) {
    d.placement_reported = true;
    if (const std::string line = d.placement.summary_line(); !line.empty()) std::fprintf(stderr, "%s\n", line.c_str());
  }

  const std::int64_t now_ns = monotonic_now_ns();
  if (now_ns - d.rate_window_start_ns >= 1'000'000'000) {
    const std::uint64_t fused = d.pipeline.counters.fused.get();
    d.rate_hz = static_cast<double>(fused - d.rate_window_start_fused) /
                (static_cast<double>(now_ns - d.rate_window_start_ns) * 1e-9);
    d.rate_window_start_ns = now_ns;
    d.rate_window_start_fused = fused;
  }

  // Progress: every stage thread went round its loop since the last report.
  bool all_moved = true;
  for (std::size_t i = 0; i < kStageCount; ++i) all_moved &= d.pipeline.stats[i].heartbeat.get() > d.heartbeat_baseline[i];
  if (all_moved) {
    for (std::size_t i = 0; i < kStageCount; ++i) d.heartbeat_baseline[i] = d.pipeline.stats[i].heartbeat.get();
  }
  result.progress = all_moved;

  nlohmann::json doc = d.build_status();
  d.log_changes(d.latest_map);
  const MapSummary& summary = d.latest_map;

  result.first_map_published = d.pipeline.first_map_published.load(std::memory_order_acquire);
  result.degraded_bits = d.pipeline.published_degraded_bits.load(std::memory_order_relaxed);
  std::string reasons;
  for (const std::string& r : degraded_reasons(result.degraded_bits)) reasons += (reasons.empty() ? "" : ",") + r;
  char line[200];
  std::snprintf(line, sizeof line, "%s: %.1f frames/s, map %llu, %s traversable / %s blocked cells in window%s%s",
                result.first_map_published ? "serving" : "starting", d.rate_hz,
                static_cast<unsigned long long>(summary.map_sequence), doc["map"]["traversable"].dump().c_str(),
                doc["map"]["non_traversable"].dump().c_str(), reasons.empty() ? "" : "; degraded: ", reasons.c_str());
  result.status_line = line;

  if (d.status_server) {
    d.published_status.publish(std::make_shared<const nlohmann::json>(std::move(doc)));
    if (summary.map_sequence != d.snapshot_sequence) {
      d.snapshot_sequence = summary.map_sequence;
      d.trail.add(summary.camera_position_m.x(), summary.camera_position_m.y());
      auto cells = std::make_shared<CellStateSnapshot>();
      const double cell_m = d.fuse.map().cell_m();
      cells->width_cells = d.fuse.snapshot_width_cells();
      cells->height_cells = d.fuse.snapshot_height_cells();
      cells->cell_states = summary.states;
      cells->extra = {{"cell_m", cell_m},
                      {"origin_x_m", summary.window_min_ix * cell_m},
                      {"origin_y_m", summary.window_min_iy * cell_m},
                      {"map_sequence", summary.map_sequence},
                      {"degraded", degraded_reasons(summary.degraded_bits)},
                      {"path_m", d.trail.points()}};
      if (summary.camera_position_m.allFinite()) {
        cells->extra["robot"] = {{"x_m", summary.camera_position_m.x()},
                                 {"y_m", summary.camera_position_m.y()},
                                 {"heading_rad", summary.camera_heading_rad}};
      }
      d.published_cells.publish(std::move(cells));
    }
  }
  return result;
}

void Daemon::stop() {
  Impl& d = *impl_;
  if (!d.started || d.stopped) return;
  d.stopped = true;
  d.pipeline.request_stop();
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
  // Marks the map WRITER_STOPPED and unlinks the name: a controller still
  // mapping it sees a consistent, explicitly frozen map.
  d.fuse.close_shm();
}

nlohmann::json Daemon::status() { return impl_->build_status(); }

}  // namespace travd::daemon
