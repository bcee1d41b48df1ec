// The typed configuration of travd and its strict TOML loader.
//
// Purpose: one place that turns a TOML file into the stage config structs, and
// refuses anything it does not understand rather than guessing, because a
// silently ignored typo in a safety threshold is worse than a daemon that does
// not start.
//
// File layout: tables [normals] [grid] [label] [fuse] [replay] [daemon]
// [threads] [kinect] [can] [pose] [odometry] [shm] [udp] [status], one per member of
// TravdConfig. The member's type is the config of whoever uses the table (the
// stage configs, the daemon's structs below, and the subsystems' own structs
// for [kinect] [can] [pose] [odometry] [shm] [udp] [status]), so nothing copies the
// loader's result into a second struct. Keys are member names, also of nested
// structs ([kinect] fx_px is kinect.intrinsics.fx_px); the two exceptions are
// named where the struct is declared (CanImuConfig). Axis permutations
// ("z,-x,-y") are read into the rotation matrix the subsystem uses
// (core/axis_permutation.hpp). Every table and key is optional; what is absent
// keeps the struct default. config/default.toml lists every key with unit,
// default and range.
//
// Contract: parse_config/load_config throw InputError for
//   * TOML syntax errors                 "FILE:LINE: TOML syntax error: ..."
//   * unknown tables and keys            "FILE:LINE: key 'label.max_stpe_m': unknown key ..."
//   * wrong value types (an integer is accepted for a float key, a float is
//     refused for an integer key)        "FILE:LINE: key 'K': expected ..."
//   * string keys outside their choices ("replay" | "kinect", ...)
//   * values out of range, including the relations between keys
//     (min_half_window_px <= max_half_window_px, min_depth_m < max_depth_m, ...)
//   * string values the subsystem would refuse or cut short when it opens
//     them: a NUL byte in any string, a shm name that is not '/name', a
//     status socket path over 107 bytes, a UDP host that is not a numeric
//     address, a CAN interface name over 15 bytes
//   * an unreadable file                 "FILE: cannot open ..."
// parse_daemon_config/load_daemon_config also refuse what only the daemon
// needs (daemon.source = "replay" without replay.sequence_dir; with
// daemon.source = "kinect", [normals] the normals stage would refuse for the
// [kinect] intrinsics); `travd run`
// and `travd check-config` both call them, so check-config passes what run
// starts from, as far as the file's text decides it (whether the sequence,
// the device or the socket's directory exist is found when run opens them).
// The accepted ranges include every stage constructor's config-only
// preconditions; limits that also depend on the camera (the normals'
// exactness bound on field of view x max_depth_m) are left to the stage,
// except for the Kinect source, whose camera is in the file (above).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "acquire/can_imu.hpp"
#include "core/axis_permutation.hpp"
#include "core/enum_names.hpp"
#include "fuse/traversability_map.hpp"
#include "kinect/kinect_source.hpp"
#include "normals/normals.hpp"
#include "pipeline/frame_steps.hpp"
#include "pose/pose_source.hpp"
#include "shm/shm_map.hpp"
#include "status/status_server.hpp"
#include "udp/map_sender.hpp"

namespace travd {

// The choices of the config, as enums (names: core/enum_names.hpp).
// "realtime": frames at their recorded times; "fast": as fast as the pipeline
// takes them, every frame (the stages then wait instead of dropping).
enum class ReplayPacing : std::uint8_t { kRealtime, kFast };
constexpr std::array<EnumName<ReplayPacing>, 2> enum_names(ReplayPacing) {
  return {{{ReplayPacing::kRealtime, "realtime"}, {ReplayPacing::kFast, "fast"}}};
}
enum class DepthSourceKind : std::uint8_t { kReplay, kKinect };
constexpr std::array<EnumName<DepthSourceKind>, 2> enum_names(DepthSourceKind) {
  return {{{DepthSourceKind::kReplay, "replay"}, {DepthSourceKind::kKinect, "kinect"}}};
}
// "replay": the sequence's accelerometer.txt; "imu": the Xsens over CAN;
// "kinect": the Kinect's own accelerometer.
enum class GravitySourceKind : std::uint8_t { kReplay, kImu, kKinect };
constexpr std::array<EnumName<GravitySourceKind>, 3> enum_names(GravitySourceKind) {
  return {{{GravitySourceKind::kReplay, "replay"}, {GravitySourceKind::kImu, "imu"}, {GravitySourceKind::kKinect, "kinect"}}};
}
enum class GravityFallback : std::uint8_t { kNone, kKinect };
constexpr std::array<EnumName<GravityFallback>, 2> enum_names(GravityFallback) {
  return {{{GravityFallback::kNone, "none"}, {GravityFallback::kKinect, "kinect"}}};
}

// Recorded TUM-layout sequences: `travd replay` and the daemon's replay source.
struct ReplayConfig {
  // Frames whose accelerometer gravity and pose disagree by more than this are
  // reported (the pose or the IMU is wrong).
  double max_gravity_disagreement_deg = 3.0;
  // Largest depth-to-pose / depth-to-IMU timestamp gap still paired.
  double max_time_difference_s = 0.05;
  // The daemon's replay source (daemon.source = "replay"); `travd replay`
  // takes its sequence on the command line instead.
  std::string sequence_dir;
  ReplayPacing pacing = ReplayPacing::kRealtime;
  bool loop = false;  // start over at the end instead of going quiet (demos)
};

// The daemon as a whole: where depth and gravity come from.
struct DaemonConfig {
  DepthSourceKind source = DepthSourceKind::kReplay;
  GravitySourceKind gravity = GravitySourceKind::kReplay;
  GravityFallback gravity_fallback = GravityFallback::kNone;  // used while the primary gravity is stale
  // Depth frames in flight through the pipeline at most. Six: one being
  // acquired, one queued into normals, three with the pool's normals buffers
  // (normals to label), one in fusion; more would only hold frames that an
  // overloaded pipeline drops for newer ones.
  int frame_pool_slots = 6;
  double input_stale_s = 0.5;             // no depth frame for this long: the map is flagged degraded
};

// CPU placement of the pipeline threads. cpu -1 = not pinned; priority
// 0 = SCHED_OTHER, 1..99 = SCHED_FIFO (needs CAP_SYS_NICE or RLIMIT_RTPRIO;
// without it the daemon says so once and runs the thread normally).
struct ThreadsConfig {
  int acquire_cpu = -1;
  int normals_cpu = -1;
  int label_cpu = -1;
  int fuse_cpu = -1;
  int acquire_fifo_priority = 0;
  int normals_fifo_priority = 0;
  int label_fifo_priority = 0;
  int fuse_fifo_priority = 0;
};

// An output the daemon runs only when `enabled` ([shm], [udp], [status]
// enabled = ...). The flag is the daemon's; the rest of the table is the
// output's own config struct, the base, which is what its constructor takes.
template <typename Config, bool kEnabledByDefault>
struct Switchable : Config {
  bool enabled = kEnabledByDefault;
};

struct TravdConfig {
  NormalsConfig normals;
  GridConfig grid;
  LabelConfig label;
  FuseConfig fuse;
  ReplayConfig replay;
  DaemonConfig daemon;
  ThreadsConfig threads;
  // The subsystems' own config structs (each header says how its keys map):
  kinect::KinectSourceConfig kinect;            // live Kinect (daemon.source = "kinect")
  CanImuConfig can;                             // Xsens IMU over SocketCAN (daemon.gravity = "imu")
  pose::PoseConfig pose;                        // where each frame's pose comes from
  OdometryConfig odometry;                      // the depth odometry (pose.source = "icp" / "icp+udp")
  Switchable<ShmWriterConfig, true> shm;        // map for the motion controller (include/travd/travd_shm.h)
  Switchable<udp::UdpSenderConfig, false> udp;  // map for the motor controller (include/travd/travd_udp.h)
  Switchable<StatusServerConfig, true> status;  // diagnostics socket
};

// The per-frame method's part of the config (pipeline/frame_steps.hpp).
inline EngineConfig engine_config(const TravdConfig& c) { return {c.normals, c.grid, c.label, c.fuse}; }

// Reads and parses path; errors name path.
TravdConfig load_config(const std::string& path);
// Parses TOML text; errors name source_name.
TravdConfig parse_config(std::string_view text, const std::string& source_name);
// The same, plus the daemon's own requirements: what `travd run` and
// `travd check-config` load (the offline commands load with the above).
TravdConfig load_daemon_config(const std::string& path);
TravdConfig parse_daemon_config(std::string_view text, const std::string& source_name);

// The effective values as TOML that parse_config accepts and reads back to the
// same values, every key commented with its unit, range and default.
std::string to_toml(const TravdConfig& config);

// Every accepted key as "table.key", in file order (for documentation checks).
std::vector<std::string> config_keys();

}  // namespace travd
