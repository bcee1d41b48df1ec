#include "daemon/status_document.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "travd/travd_shm.h"
#include "travd_version.h"

namespace travd::daemon {
namespace {

nlohmann::json finite_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nullptr; }

nlohmann::json histogram_json(const rt::LatencyHistogram& histogram) {
  const rt::LatencySnapshot s = histogram.snapshot();
  const bool any = s.count > 0;
  return {{"count", s.count},
          {"p50_ms", any ? nlohmann::json(s.percentile_ms(0.50)) : nullptr},
          {"p99_ms", any ? nlohmann::json(s.percentile_ms(0.99)) : nullptr},
          {"max_ms", any ? nlohmann::json(s.max_ms()) : nullptr},
          {"mean_ms", any ? nlohmann::json(s.mean_ms()) : nullptr}};
}

nlohmann::json frames_json(const PipelineState& p, double rate_hz) {
  // Frames a stage skipped for a newer one. Episodes of a full pool are
  // counted apart: the frames lost then never reached the daemon (the
  // driver drops them and counts them in source/kinect).
  std::uint64_t dropped = 0;
  for (const StageStats& st : p.stats) dropped += st.dropped.get();
  const FrameCounters& c = p.counters;
  return {{"acquired", c.acquired.get()},
          {"processed", c.fused.get()},
          {"published", c.maps_published.get()},
          {"republished_stale", c.republished_stale.get()},
          {"dropped", dropped},
          {"pool_exhausted", c.pool_exhausted.get()},
          {"bad_frames", c.bad_frames.get()},
          {"without_pose", c.without_pose.get()},
          {"without_gravity", c.without_gravity.get()},
          {"unreliable_pose", c.unreliable_pose.get()},
          {"publish_errors", c.publish_errors.get()},
          {"rate_hz", rate_hz},
          {"in_flight", p.pool.in_flight()},
          {"pool_slots", p.pool.size()},
          {"normals_buffers", p.pool.normals_buffers()},
          {"normals_buffers_in_use", p.pool.normals_in_use()},
          {"queue_policy", p.policy == QueuePolicy::kEvery ? "every_frame" : "newest_frame"}};
}

nlohmann::json stages_json(const PipelineState& p, const rt::ThreadPlacementReport& placement) {
  nlohmann::json stages = nlohmann::json::object();
  for (std::size_t i = 0; i < kStageCount; ++i) {
    nlohmann::json stage = histogram_json(p.stats[i].work);
    stage["dropped"] = p.stats[i].dropped.get();
    stage["cpu_s"] = p.stats[i].cpu_s.load(std::memory_order_relaxed);
    if (const rt::PlacementResult* placed = placement.result(i)) {
      stage["pinned"] = placed->pinned;
      stage["fifo"] = placed->fifo;
    }
    stages[to_string(static_cast<Stage>(i))] = stage;
  }
  return stages;
}

const char* to_string(GravitySource source) {
  switch (source) {
    case GravitySource::kNone: return "none";
    case GravitySource::kOrientation: return "orientation";
    case GravitySource::kAcceleration: return "acceleration";
  }
  return "?";
}

// The gravity of the latest frame: what an engineer checks the mounting with.
nlohmann::json gravity_in_use_json(const GravityReport& g, const char* source_name, std::int64_t now_ns) {
  nlohmann::json out = {{"from", gravity_origin_name(g.origin, source_name)},
                        {"verdict", to_string(g.check.verdict)},
                        {"used", g.present && g.check.plausible()},
                        {"gravity_cam_mps2", nullptr},
                        {"pitch_down_deg", nullptr},
                        {"roll_deg", nullptr},
                        {"age_s", nullptr}};
  if (!g.present) return out;
  out["gravity_cam_mps2"] = {g.gravity_cam.x(), g.gravity_cam.y(), g.gravity_cam.z()};
  out["pitch_down_deg"] = finite_or_null(g.check.tilt.pitch_down_deg);
  out["roll_deg"] = finite_or_null(g.check.tilt.roll_deg);
  out["age_s"] = static_cast<double>(now_ns - g.reading_time_ns) * 1e-9;
  return out;
}

nlohmann::json imu_gravity_json(const CanImuStatus& imu) {
  nlohmann::json out = {{"source", to_string(imu.gravity.source)},
                        {"stale", imu.gravity.stale},
                        {"age_s", finite_or_null(imu.gravity.age_s)}};
  if (imu.gravity.gravity_cam_mps2.allFinite()) {
    out["gravity_cam_mps2"] = {imu.gravity.gravity_cam_mps2.x(), imu.gravity.gravity_cam_mps2.y(),
                               imu.gravity.gravity_cam_mps2.z()};
  }
  return out;
}

nlohmann::json can_json(const std::string& interface_name, const CanImuStatus& imu,
                        const CanControllerDiagnostics& controller) {
  nlohmann::json classes = nlohmann::json::object();
  for (std::size_t k = 0; k < kCanErrorClassCount; ++k) {
    classes[travd::to_string(static_cast<CanErrorClass>(k))] = imu.error_frames.by_class[k];
  }
  const auto counter_or_null = [&](std::uint16_t value) {
    return controller.error_counters_available ? nlohmann::json(value) : nlohmann::json(nullptr);
  };
  return {{"interface", interface_name},
          {"controller_state", travd::to_string(controller.state)},
          {"tx_error_count", counter_or_null(controller.tx_error_count)},
          {"rx_error_count", counter_or_null(controller.rx_error_count)},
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

// "tx,ty,rz": the twist axes (camera frame) the latest frame could not observe.
std::string weak_axes_text(std::uint8_t mask) {
  static constexpr std::array<const char*, 6> kNames{"rx", "ry", "rz", "tx", "ty", "tz"};
  std::string out;
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if ((mask & (1u << i)) == 0) continue;
    if (!out.empty()) out += ",";
    out += kNames[i];
  }
  return out;
}

nlohmann::json pose_json(const pose::PoseSource& source) {
  const pose::PoseSourceCounters p = source.counters();
  nlohmann::json reasons = nlohmann::json::object();
  for (std::size_t k = 0; k < pose::kPoseReasonCount; ++k) {
    if (p.by_reason[k] > 0) reasons[pose::to_string(static_cast<pose::PoseReason>(k))] = p.by_reason[k];
  }
  nlohmann::json out = {{"source", source.name()}, {"lookups", p.lookups},       {"good", p.good},
                        {"unreliable", p.unreliable}, {"unavailable", p.unavailable}, {"reasons", reasons}};
  if (p.has_icp) {
    out["icp"] = {{"frames", p.icp.frames},
                  {"good", p.icp.good},
                  {"degenerate", p.icp.degenerate},
                  {"lost", p.icp.lost},
                  {"keyframes", p.icp.keyframes},
                  {"prior_used", p.icp.prior_used},
                  {"rotation_prior_used", p.icp.rotation_prior_used},
                  {"inlier_share", p.icp.inlier_share},
                  {"rms_residual_m", p.icp.rms_residual_m},
                  {"weak_axes", weak_axes_text(p.icp.weak_mask)}};
  }
  if (p.has_odometry) {
    // Every verdict the receiver counts, so a flood or a broken sender shows here.
    const pose::OdometryReceiverCounters& r = p.receiver;
    out["odometry"] = {{"datagrams", r.datagrams},
                       {"accepted", r.accepted},
                       {"out_of_order", r.out_of_order},
                       {"duplicates", r.duplicates},
                       {"crc_failures", r.crc_failures},
                       {"bad_length", r.bad_length},
                       {"bad_magic", r.bad_magic},
                       {"bad_version", r.bad_version},
                       {"bad_header_size", r.bad_header_size},
                       {"bad_flags", r.bad_flags},
                       {"bad_value", r.bad_value},
                       {"bad_timestamp", r.bad_timestamp},
                       {"bad_quaternion", r.bad_quaternion},
                       {"implausible_position", r.implausible_position},
                       {"implausible_motion", r.implausible_motion},
                       {"refusing", r.refusing},
                       {"sequence_gaps", r.sequence_gaps},
                       {"kernel_drops", r.kernel_drops},
                       {"receive_errors", r.receive_errors},
                       {"last_errno", r.last_errno},
                       {"realtime_stamped", r.realtime_stamped}};
  }
  return out;
}

nlohmann::json map_json(const MapSummary& map, const FuseStage& fuse, std::int64_t now_ns) {
  std::array<std::size_t, 4> per_state{};
  for (const std::uint8_t state : map.states) ++per_state[std::min<std::size_t>(state, 3)];
  const double cell_m = fuse.map().cell_m();
  return {{"map_sequence", map.map_sequence},
          {"observed_cells", map.observed_cells},
          {"cell_m", cell_m},
          {"window_cells", {fuse.snapshot_width_cells(), fuse.snapshot_height_cells()}},
          {"unobserved", per_state[0]},
          {"unknown", per_state[1]},
          {"traversable", per_state[2]},
          {"non_traversable", per_state[3]},
          {"camera_position_m", {map.camera_position_m.x(), map.camera_position_m.y(), map.camera_position_m.z()}},
          {"age_s", map.map_sequence > 0 ? nlohmann::json(static_cast<double>(now_ns - map.capture_time_ns) * 1e-9)
                                         : nullptr}};
}

nlohmann::json udp_json(const udp::UdpMapSender& sender, const udp::UdpSenderCounters& u) {
  return {{"destination", sender.destination()},
          {"datagrams_per_update", sender.datagrams_per_update()},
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

}  // namespace

std::vector<std::string> degraded_reasons(std::uint32_t bits) {
  std::vector<std::string> reasons;
  if ((bits & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0) reasons.emplace_back("input_stale");
  if ((bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) != 0) reasons.emplace_back("pose_unreliable");
  if ((bits & TRAVD_SHM_DEGRADED_TRUNCATED_VIEW) != 0) reasons.emplace_back("truncated_view");
  if ((bits & TRAVD_SHM_DEGRADED_OVERRUN) != 0) reasons.emplace_back("overrun");
  if ((bits & TRAVD_SHM_DEGRADED_WINDOW_HELD) != 0) reasons.emplace_back("window_held");
  if ((bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0) reasons.emplace_back("writer_stopped");
  return reasons;
}

std::string gravity_origin_name(GravityOrigin origin, const char* source_name) {
  if (origin == GravityOrigin::kSource) return source_name;
  if (origin == GravityOrigin::kSourceFallback) return std::string(source_name) + "_fallback";
  return to_string(origin);
}

nlohmann::json build_status(const StatusInputs& in) {
  nlohmann::json doc;
  doc["version"] = TRAVD_VERSION_FULL;
  doc["uptime_s"] = in.uptime_s;
  doc["state"] = in.state;
  const std::uint32_t bits = in.pipeline.published_degraded_bits.load(std::memory_order_relaxed);
  doc["degraded"] = {{"bits", bits}, {"reasons", degraded_reasons(bits)}};
  doc["frames"] = frames_json(in.pipeline, in.rate_hz);
  doc["stages"] = stages_json(in.pipeline, in.placement);
  doc["latency"] = {{"arrival_to_publish", histogram_json(in.pipeline.arrival_to_publish)}};
  doc["source"] = in.source.status();
  if (in.source.name() == std::string_view("kinect")) doc["kinect"] = doc["source"];

  const TravdConfig& c = in.config;
  nlohmann::json gravity = {
      {"source", name_of(c.daemon.gravity)},
      {"fallback", name_of(c.daemon.gravity_fallback)},
      {"stale", in.pipeline.gravity_stale_now.load(std::memory_order_relaxed)},
      {"in_use", gravity_in_use_json(in.gravity, in.source.name(), in.now_ns)},
      {"mount_limits",
       {{"pitch_down_min_deg", in.mount_limits.camera_pitch_down_min_deg},
        {"pitch_down_max_deg", in.mount_limits.camera_pitch_down_max_deg},
        {"roll_max_deg", in.mount_limits.camera_roll_max_deg}}},
      {"implausible_frames", in.pipeline.counters.gravity_implausible.get()}};
  if (in.can != nullptr) {
    const CanImuStatus imu = in.can->status(CanImuReader::monotonic_now_s());
    gravity["imu"] = imu_gravity_json(imu);
    doc["can"] = can_json(c.can.interface_name, imu, in.can_controller);
  }
  doc["gravity"] = gravity;
  doc["pose"] = pose_json(in.pose_source);
  doc["map"] = map_json(in.map, in.fuse, in.now_ns);
  if (const ShmMapWriter* shm = in.fuse.shm()) {
    // (The writer's own counters belong to the fuse thread; the summary is
    // the hand-over of its map sequence.)
    doc["shm"] = {{"name", shm->name()}, {"map_sequence", in.map.map_sequence}, {"size_bytes", shm->size_bytes()}};
  }
  if (const udp::UdpMapSender* sender = in.fuse.udp_sender()) doc["udp"] = udp_json(*sender, in.map.udp);
  std::uint64_t log_lines_lost = 0;
  for (const rt::EventLog& log : in.pipeline.logs) log_lines_lost += log.lost();
  doc["log_lines_lost"] = log_lines_lost;
  return doc;
}

}  // namespace travd::daemon
