#include "config/config_table.hpp"

#include <net/if.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "core/value_range.hpp"

namespace travd::config_table {
namespace {

// The member at the end of a path of member pointers (table, [sub-struct,] key).
template <auto... kPath>
auto& member_of(TravdConfig& config) {
  return (config.*....*kPath);
}

template <auto... kPath>
ChoiceRef choice_of() {
  using E = std::remove_cvref_t<decltype(member_of<kPath...>(std::declval<TravdConfig&>()))>;
  return {[](const TravdConfig& c) { return name_of(member_of<kPath...>(const_cast<TravdConfig&>(c))); },
          [](TravdConfig& c, std::string_view text) {
            const std::optional<E> value = enum_from_name<E>(text);
            if (value) member_of<kPath...>(c) = *value;
            return value.has_value();
          },
          [](std::string_view separator) { return enum_choices<E>(separator); }};
}


// shm/shm_map.hpp's rule, the one ShmMapWriter applies.
std::string valid_shm_name(const std::string& value) { return shm_name_problem(value); }

// The rules below are the ones `travd run` meets when it opens the socket
// or interface, checked here so that `travd check-config` refuses the same
// files (no NUL byte reaches them: the loader refuses it in every string key).

std::string valid_socket_path(const std::string& value) {
  // bind(2) takes the path in sockaddr_un::sun_path, NUL-terminated
  // (status/status_server.cpp refuses the same lengths).
  constexpr std::size_t kMaxBytes = sizeof(sockaddr_un{}.sun_path) - 1;
  if (value.empty() || value.size() > kMaxBytes) {
    return "must be 1.." + std::to_string(kMaxBytes) + " bytes (sockaddr_un), got " + std::to_string(value.size());
  }
  return {};
}

std::string numeric_address(const std::string& value) {
  // The same lookup as the UDP sender and the odometry receiver make: numeric
  // only, since DNS could block start-up on a robot whose network is not up.
  if (value.empty()) return "must not be empty";
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* resolved = nullptr;
  const int gai = ::getaddrinfo(value.c_str(), "1", &hints, &resolved);
  if (resolved != nullptr) ::freeaddrinfo(resolved);
  if (gai != 0) return "not a numeric IPv4/IPv6 address: " + std::string(::gai_strerror(gai)) + ", got '" + value + "'";
  return {};
}

std::string valid_interface_name(const std::string& value) {
  // The CAN reader refuses longer names (acquire/can_imu.cpp): ifreq holds IFNAMSIZ with its NUL.
  if (value.empty()) return "must not be empty";
  if (value.size() >= IFNAMSIZ) {
    return "must be a network interface name of 1.." + std::to_string(IFNAMSIZ - 1) + " characters, got '" + value +
           "'";
  }
  return {};
}

// Appended rather than "\"" + std::string(text) + "\"": GCC 12 at -O3 reports
// a false -Wrestrict overlap in that form (its bug 105329), which -Werror turns
// into a failed Release build.
std::string quoted(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out += '"';
  out += text;
  out += '"';
  return out;
}

// What `travd run` needs beyond what every command needs: the offline
// commands (replay, odometry) take their sequence on the command line, the
// daemon takes it from the file. Messages name both keys, as below.
const std::array kDaemonRelations = {
    Relation{{"replay.sequence_dir", "daemon.source"},
             [](const TravdConfig& c) -> std::string {
               if (c.daemon.source != DepthSourceKind::kReplay || !c.replay.sequence_dir.empty()) return {};
               return "replay.sequence_dir must name a TUM-layout sequence when daemon.source = \"replay\"";
             }},
    Relation{{"daemon.source", "normals.max_depth_m"},
             [](const TravdConfig& c) -> std::string {
               // The Kinect's camera is the [kinect] intrinsics, so the normals'
               // exactness bound (field of view x max_depth_m) is known from the
               // file; a replay's camera is the sequence's, checked when run opens it.
               if (c.daemon.source != DepthSourceKind::kKinect) return {};
               try {
                 check_normals_config(c.normals, c.kinect.intrinsics);
               } catch (const std::invalid_argument& e) {
                 return "daemon.source = \"kinect\": [normals] (normals.max_depth_m " +
                        format_number(c.normals.max_depth_m) + " m) unusable with the [kinect] intrinsics: " + e.what();
               }
               return {};
             }},
};

// Binds a row to TravdConfig::table.key so the TOML key is the member name by
// construction.
#define TRAVD_CONFIG_KEY(table, key) \
  #table, #key, &member_of<&TravdConfig::table, &decltype(TravdConfig::table)::key>
// A key of a struct nested in the table's struct (e.g. [pose] mount.camera_x_m).
#define TRAVD_CONFIG_SUBKEY(table, sub, key)                                        \
  #table, #key,                                                                      \
      &member_of<&TravdConfig::table, &decltype(TravdConfig::table)::sub,            \
                 &decltype(decltype(TravdConfig::table)::sub)::key>
// A key whose member is named otherwise (CanImuConfig says which): the path
// of members inside the table's struct is spelled out.
#define TRAVD_CONFIG_MEMBER(table, key, ...) #table, #key, &member_of<&TravdConfig::table, __VA_ARGS__>
// An enum key.
#define TRAVD_CONFIG_CHOICE(table, key) \
  #table, #key, choice_of<&TravdConfig::table, &decltype(TravdConfig::table)::key>()

const std::array kFields = {
    // [normals]
    Field{TRAVD_CONFIG_KEY(normals, window_m), closed(0.01, 0.5), "m",
          "edge of the metric patch each normal window covers"},
    Field{TRAVD_CONFIG_KEY(normals, min_half_window_px), closed(1, kMaxSupportedHalfWindowPx), "px",
          "smallest half window (far surfaces); <= max_half_window_px"},
    Field{TRAVD_CONFIG_KEY(normals, max_half_window_px), closed(1, kMaxSupportedHalfWindowPx), "px",
          "largest half window (near surfaces)"},
    Field{TRAVD_CONFIG_KEY(normals, min_valid_fraction), open_closed(0.0, 1.0), "",
          "share of window pixels that must hold depth for a normal"},
    Field{TRAVD_CONFIG_KEY(normals, discontinuity_jump_m_at_1m), open_closed(0.0, 1.0), "m",
          "neighbour depth jump marking a discontinuity at 1 m (scales with z^2)"},
    Field{TRAVD_CONFIG_KEY(normals, min_depth_m), closed_open(0.05, kMaxSupportedDepthM), "m",
          "nearer depths are invalid; < max_depth_m"},
    Field{TRAVD_CONFIG_KEY(normals, max_depth_m), open_closed(0.05, kMaxSupportedDepthM), "m",
          "farther depths are invalid"},
    Field{TRAVD_CONFIG_KEY(normals, evaluate_every_nth_row), closed(1, 2), "rows",
          "1: every pixel's window; 2: even rows only, odd rows copy the normal above"},
    Field{TRAVD_CONFIG_KEY(normals, evaluate_every_nth_column), closed(1, 2), "columns",
          "1: every column's window; 2: even columns only, odd ones copy the normal left"},
    // [grid]
    Field{TRAVD_CONFIG_KEY(grid, cell_m), closed(0.005, 0.5), "m", "edge of the cubic grid cells and map cells"},
    Field{TRAVD_CONFIG_KEY(grid, skip_odd_rows_min_rows_per_cell), closed(0, 64), "rows",
          "0: every point into the grid; else an odd-row point is left out where its cell spans >= this many rows"},
    // [label]
    Field{TRAVD_CONFIG_KEY(label, robot_height_m), open_closed(0.0, 5.0), "m",
          "free gap above which cells cannot touch the robot"},
    Field{TRAVD_CONFIG_KEY(label, max_step_m), open_closed(0.0, 1.0), "m", "tallest step the robot can climb"},
    Field{TRAVD_CONFIG_KEY(label, step_radius_m), closed(0.0, 1.0), "m",
          "x-y radius searched for steps; <= 16 grid cells"},
    Field{TRAVD_CONFIG_KEY(label, max_slope_deg), open_closed(0.0, 89.0), "deg", "steepest drivable slope"},
    Field{TRAVD_CONFIG_KEY(label, slope_filter_arm_cells), closed(0, 8), "cells",
          "arm of the cross opening the steep mask (0 = no opening)"},
    Field{TRAVD_CONFIG_KEY(label, min_points_per_cell), closed(1, 100000), "points",
          "cells with fewer points are ignored"},
    Field{TRAVD_CONFIG_KEY(label, detect_drops), {}, "",
          "apply the step rule across drop edges hidden in their own shadow (beyond the paper)"},
    Field{TRAVD_CONFIG_KEY(label, distrust_truncated_columns), {}, "",
          "no traversable verdict near a column cut by the image border (false = paper)"},
    Field{TRAVD_CONFIG_KEY(label, shadow_edge_max_range_m), closed(0.0, kMaxSupportedDepthM), "m",
          "the same near a shadow edge nearer than this (0 = off)"},
    // [fuse]
    Field{TRAVD_CONFIG_KEY(fuse, min_probability), open_open(0.0, 0.5), "",
          "lower clamp of the non-traversable probability; < 0.5 - unknown_band"},
    Field{TRAVD_CONFIG_KEY(fuse, max_probability), open_open(0.5, 1.0), "",
          "upper clamp of the non-traversable probability; > 0.5 + unknown_band"},
    Field{TRAVD_CONFIG_KEY(fuse, unknown_band), closed_open(0.0, 0.5), "",
          "cells within this of probability 0.5 are unknown"},
    Field{TRAVD_CONFIG_KEY(fuse, min_range_m), closed(0.01, 10.0), "m",
          "ranges below this are raised to it in the sensor model"},
    Field{TRAVD_CONFIG_KEY(fuse, height_rules), {}, "",
          "fuse heights; step rule on them; decide the border rule's cells by them (false = paper)"},
    // [replay]
    Field{TRAVD_CONFIG_KEY(replay, max_gravity_disagreement_deg), open_closed(0.0, 180.0), "deg",
          "IMU gravity vs pose disagreement that gets a frame reported"},
    Field{TRAVD_CONFIG_KEY(replay, max_time_difference_s), closed(0.0, 1.0), "s",
          "largest depth-to-pose / depth-to-IMU timestamp gap still paired"},
    Field{TRAVD_CONFIG_KEY(replay, sequence_dir), {}, "", "TUM-layout sequence the daemon replays (daemon.source = \"replay\")"},
    Field{TRAVD_CONFIG_CHOICE(replay, pacing), {}, "",
          "realtime: frames at their recorded times; fast: every frame, as fast as the pipeline takes them"},
    Field{TRAVD_CONFIG_KEY(replay, loop), {}, "", "start the sequence over at its end instead of going quiet"},
    // [daemon]
    Field{TRAVD_CONFIG_CHOICE(daemon, source), {}, "", "where depth frames come from"},
    Field{TRAVD_CONFIG_CHOICE(daemon, gravity), {}, "",
          "where gravity comes from: the sequence's accelerometer, the CAN IMU, or the Kinect's accelerometer"},
    Field{TRAVD_CONFIG_CHOICE(daemon, gravity_fallback), {}, "", "gravity used while the primary one is stale"},
    Field{TRAVD_CONFIG_KEY(daemon, frame_pool_slots), closed(4, 64), "frames",
          "depth frames in flight through the pipeline at most (allocated at start)"},
    Field{TRAVD_CONFIG_KEY(daemon, input_stale_s), open_closed(0.0, 60.0), "s",
          "no depth frame for this long flags the map degraded (input stale)"},
    // [threads]
    Field{TRAVD_CONFIG_KEY(threads, acquire_cpu), closed(-1, 1023), "cpu", "CPU of the acquisition thread (-1 = not pinned)"},
    Field{TRAVD_CONFIG_KEY(threads, normals_cpu), closed(-1, 1023), "cpu", "CPU of the normals thread (-1 = not pinned)"},
    Field{TRAVD_CONFIG_KEY(threads, label_cpu), closed(-1, 1023), "cpu", "CPU of the grid + labels thread (-1 = not pinned)"},
    Field{TRAVD_CONFIG_KEY(threads, fuse_cpu), closed(-1, 1023), "cpu", "CPU of the fusion + publishing thread (-1 = not pinned)"},
    Field{TRAVD_CONFIG_KEY(threads, acquire_fifo_priority), closed(0, 99), "", "SCHED_FIFO priority (0 = SCHED_OTHER)"},
    Field{TRAVD_CONFIG_KEY(threads, normals_fifo_priority), closed(0, 99), "", "SCHED_FIFO priority (0 = SCHED_OTHER)"},
    Field{TRAVD_CONFIG_KEY(threads, label_fifo_priority), closed(0, 99), "", "SCHED_FIFO priority (0 = SCHED_OTHER)"},
    Field{TRAVD_CONFIG_KEY(threads, fuse_fifo_priority), closed(0, 99), "", "SCHED_FIFO priority (0 = SCHED_OTHER)"},
    // [kinect]
    Field{TRAVD_CONFIG_KEY(kinect, device_index), closed(0, 15), "", "libfreenect device number"},
    Field{TRAVD_CONFIG_KEY(kinect, initial_backoff_s), open_closed(0.0, 3600.0), "s",
          "first wait before reconnecting; <= max_backoff_s"},
    Field{TRAVD_CONFIG_KEY(kinect, max_backoff_s), open_closed(0.0, 3600.0), "s", "longest wait between reconnect attempts"},
    Field{TRAVD_CONFIG_KEY(kinect, stall_timeout_s), open_closed(0.0, 60.0), "s",
          "streaming without a depth frame for this long counts as a lost device"},
    Field{TRAVD_CONFIG_KEY(kinect, accel_period_s), open_closed(0.0, 60.0), "s", "accelerometer read interval"},
    Field{TRAVD_CONFIG_KEY(kinect, accel_axes_in_camera), {}, "",
          "camera-frame direction of accelerometer axes x,y,z (signed permutation; a real Kinect v1: -x,-y,z)"},
    Field{TRAVD_CONFIG_SUBKEY(kinect, intrinsics, fx_px), closed(100.0, 2000.0), "px", "IR depth camera focal length x (640x480)"},
    Field{TRAVD_CONFIG_SUBKEY(kinect, intrinsics, fy_px), closed(100.0, 2000.0), "px", "IR depth camera focal length y (640x480)"},
    Field{TRAVD_CONFIG_SUBKEY(kinect, intrinsics, cx_px), closed(0.0, 639.0), "px", "IR depth camera principal point x"},
    Field{TRAVD_CONFIG_SUBKEY(kinect, intrinsics, cy_px), closed(0.0, 479.0), "px", "IR depth camera principal point y"},
    // [can]
    Field{TRAVD_CONFIG_MEMBER(can, interface, &CanImuConfig::interface_name), {}, "", "SocketCAN interface of the IMU", valid_interface_name},
    Field{TRAVD_CONFIG_SUBKEY(can, gravity, stale_after_s), open_closed(0.0, 60.0), "s",
          "no IMU gravity for this long: gravity stale, map degraded"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, acceleration_id), closed(0, 0x7FF), "", "11-bit id of Acceleration (Xsens 0x034)"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, quaternion_id), closed(0, 0x7FF), "", "11-bit id of Quaternion (Xsens 0x021)"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, sample_time_id), closed(0, 0x7FF), "", "11-bit id of SampleTime (Xsens 0x005)"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, status_word_id), closed(0, 0x7FF), "", "11-bit id of StatusWord (Xsens 0x011)"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, acceleration_mps2_per_lsb), open_closed(0.0, 1.0), "m/s^2",
          "acceleration scale (Xsens 2^-8)"},
    Field{TRAVD_CONFIG_SUBKEY(can, xsens, quaternion_per_lsb), open_closed(0.0, 1.0), "", "quaternion scale (Xsens 1/32767)"},
    Field{TRAVD_CONFIG_MEMBER(can, imu_axes_in_camera, &CanImuConfig::gravity,
                              &GravityEstimatorConfig::imu_to_camera_rotation), {}, "",
          "camera-frame direction of IMU axes x,y,z (signed permutation)"},
    Field{TRAVD_CONFIG_SUBKEY(can, gravity, acceleration_time_constant_s), open_closed(0.0, 60.0), "s",
          "low-pass time constant of gravity from acceleration"},
    Field{TRAVD_CONFIG_SUBKEY(can, gravity, require_filter_valid), {}, "",
          "ignore quaternions while the IMU's StatusWord says its filter is not valid"},
    // [pose]
    Field{TRAVD_CONFIG_CHOICE(pose, source), {}, "",
          "camera pose: the replay's ground truth, base odometry over UDP, none (gravity only), travd's depth odometry (icp), or it refining the UDP odometry (icp+udp)"},
    Field{TRAVD_CONFIG_KEY(pose, udp_listen_host), {}, "", "numeric address the odometry receiver binds", numeric_address},
    Field{TRAVD_CONFIG_KEY(pose, udp_port), closed(1, 65535), "", "UDP port of the odometry receiver"},
    Field{TRAVD_CONFIG_KEY(pose, max_interpolation_gap_s), closed(0.0, 10.0), "s",
          "largest gap between two odometry samples still interpolated"},
    Field{TRAVD_CONFIG_KEY(pose, max_extrapolation_s), closed(0.0, 10.0), "s",
          "furthest a frame may lie beyond the newest odometry sample"},
    Field{TRAVD_CONFIG_KEY(pose, max_position_m), closed(1.0, 100000.0), "m",
          "odometry datagrams with a position coordinate beyond this are refused as implausible"},
    Field{TRAVD_CONFIG_KEY(pose, max_odometry_speed_mps), open_closed(0.0, 100.0), "m/s",
          "odometry moving the base faster than this since the last accepted datagram is refused"},
    Field{TRAVD_CONFIG_KEY(pose, max_odometry_turn_rate_deg_s), open_closed(0.0, 3600.0), "deg/s",
          "odometry turning the base faster than this since the last accepted datagram is refused"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_x_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, forward"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_y_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, left"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_z_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, up"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_yaw_deg), closed(-180.0, 180.0), "deg",
          "heading of the camera's horizontal forward relative to base x"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount_limits, camera_pitch_down_min_deg), closed(-90.0, 90.0), "deg",
          "least pitch below the horizon the mount allows; gravity implying less is not used"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount_limits, camera_pitch_down_max_deg), closed(-90.0, 90.0), "deg",
          "greatest pitch below the horizon the mount allows"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount_limits, camera_roll_max_deg), closed(0.0, 180.0), "deg",
          "greatest roll about the optical axis the mount allows (upside down = 180)"},
    // [odometry]: the depth odometry (pose.source = "icp" / "icp+udp"; odometry/odometry_config.hpp)
    Field{TRAVD_CONFIG_KEY(odometry, finest_stride_px), odometry_range::finest_stride_px, "px", "pixel stride of the finest coarse-to-fine level"},
    Field{TRAVD_CONFIG_KEY(odometry, pyramid_levels), odometry_range::pyramid_levels, "", "coarse-to-fine levels (each coarser one doubles the stride)"},
    Field{TRAVD_CONFIG_KEY(odometry, max_iterations_per_level), odometry_range::max_iterations_per_level, "", "Gauss-Newton steps per level at most"},
    Field{TRAVD_CONFIG_KEY(odometry, model_stride_px), odometry_range::model_stride_px, "px", "every n-th keyframe pixel is kept in the model"},
    Field{TRAVD_CONFIG_KEY(odometry, max_correspondence_m), odometry_range::max_correspondence_m, "m", "largest point-to-point distance of a pair"},
    Field{TRAVD_CONFIG_KEY(odometry, max_normal_angle_deg), odometry_range::max_normal_angle_deg, "deg", "largest angle between the normals of a pair"},
    Field{TRAVD_CONFIG_CHOICE(odometry, robust_loss), {}, "", "robust weight of the residuals: huber keeps every pair, tukey drops far ones"},
    Field{TRAVD_CONFIG_KEY(odometry, robust_scale_m), odometry_range::robust_scale_m, "m", "scale of the robust weight"},
    Field{TRAVD_CONFIG_KEY(odometry, point_sigma_m), odometry_range::point_sigma_m, "m", "standard deviation of one point-to-plane residual"},
    Field{TRAVD_CONFIG_KEY(odometry, converged_translation_m), odometry_range::converged_translation_m, "m", "a level stops below this update (and the rotation one)"},
    Field{TRAVD_CONFIG_KEY(odometry, converged_rotation_deg), odometry_range::converged_rotation_deg, "deg", "a level stops below this update (and the translation one)"},
    Field{TRAVD_CONFIG_KEY(odometry, normal_window_m), odometry_range::normal_window_m, "m", "metric window of the odometry's own normals (0: the normals stage's)"},
    Field{TRAVD_CONFIG_KEY(odometry, normal_max_half_window_px), odometry_range::normal_max_half_window_px, "px", "largest half window of the odometry's own normals"},
    Field{TRAVD_CONFIG_KEY(odometry, normal_jump_m_at_1m), odometry_range::normal_jump_m_at_1m, "m", "depth jump between the window's neighbouring taps, at 1 m (times z^2), that refuses a normal"},
    Field{TRAVD_CONFIG_KEY(odometry, normal_keep_stage_within_deg), odometry_range::normal_keep_stage_within_deg, "deg", "own normals within this angle of the normals stage's take the stage's (0: own everywhere)"},
    Field{TRAVD_CONFIG_KEY(odometry, gravity_sigma_deg), odometry_range::gravity_sigma_deg, "deg", "sigma of the gravity tilt prior (<= 0: no prior)"},
    Field{TRAVD_CONFIG_KEY(odometry, min_information_eigenvalue), odometry_range::min_information_eigenvalue, "", "scaled information below which a direction is weak (degenerate view)"},
    Field{TRAVD_CONFIG_KEY(odometry, weak_rejoin_factor), odometry_range::weak_rejoin_factor, "", "a direction weak in the previous frame is ramped back in until this many times min_information_eigenvalue"},
    Field{TRAVD_CONFIG_KEY(odometry, velocity_window_frames), odometry_range::velocity_window_frames, "frames", "constant-velocity guess: mean motion per frame over this many tracked frames"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_translation_m), odometry_range::keyframe_translation_m, "m", "motion from the keyframe that makes a new one"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_rotation_deg), odometry_range::keyframe_rotation_deg, "deg", "rotation from the keyframe that makes a new one"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_min_inlier_share), odometry_range::keyframe_min_inlier_share, "", "inlier share below which the frame becomes the keyframe"},
    Field{TRAVD_CONFIG_KEY(odometry, min_inlier_share), odometry_range::min_inlier_share, "", "inlier share below which tracking is lost; <= keyframe_min_inlier_share"},
    Field{TRAVD_CONFIG_KEY(odometry, min_inliers), odometry_range::min_inliers, "pairs", "pairs below which tracking is lost"},
    Field{TRAVD_CONFIG_KEY(odometry, max_rms_residual_m), odometry_range::max_rms_residual_m, "m", "RMS residual above which tracking is lost"},
    Field{TRAVD_CONFIG_KEY(odometry, max_speed_mps), odometry_range::max_speed_mps, "m/s", "camera speed above which a motion is an implausible jump"},
    Field{TRAVD_CONFIG_KEY(odometry, max_rotation_rate_deg_s), odometry_range::max_rotation_rate_deg_s, "deg/s", "rotation rate above which a motion is an implausible jump"},
    Field{TRAVD_CONFIG_KEY(odometry, min_frame_interval_s), odometry_range::min_frame_interval_s, "s", "shortest interval the jump rates are computed over"},
    // [shm]
    Field{TRAVD_CONFIG_KEY(shm, enabled), {}, "", "publish the map window in POSIX shared memory"},
    Field{TRAVD_CONFIG_KEY(shm, name), {}, "", "shm_open name of the segment", valid_shm_name},
    Field{TRAVD_CONFIG_KEY(shm, width_cells), closed(1, 8192), "cells", "window width (x), centred on the camera"},
    Field{TRAVD_CONFIG_KEY(shm, height_cells), closed(1, 8192), "cells", "window height (y)"},
    Field{TRAVD_CONFIG_KEY(shm, mode), closed(0, 0777), "octal", "permission bits of the segment"},
    // [udp]
    Field{TRAVD_CONFIG_KEY(udp, enabled), {}, "", "send the map window as UDP datagrams"},
    Field{TRAVD_CONFIG_KEY(udp, host), {}, "", "numeric IPv4/IPv6 address of the motor controller", numeric_address},
    Field{TRAVD_CONFIG_KEY(udp, port), closed(1, 65535), "", "its UDP port"},
    Field{TRAVD_CONFIG_KEY(udp, decimation), closed(1, 1000), "", "send every n-th map update"},
    Field{TRAVD_CONFIG_KEY(udp, width_cells), closed(1, 4096), "cells", "window width (x), centred on the camera"},
    Field{TRAVD_CONFIG_KEY(udp, height_cells), closed(1, 4096), "cells", "window height (y)"},
    // [status]
    Field{TRAVD_CONFIG_KEY(status, enabled), {}, "", "serve the diagnostics socket"},
    Field{TRAVD_CONFIG_KEY(status, socket_path), {}, "", "path of the Unix stream socket", valid_socket_path},
    Field{TRAVD_CONFIG_KEY(status, socket_mode), closed(0, 0777), "octal", "permission bits of the socket file"},
    Field{TRAVD_CONFIG_KEY(status, max_clients), closed(1, 1024), "", "clients served at once"},
};

#undef TRAVD_CONFIG_KEY
#undef TRAVD_CONFIG_SUBKEY
#undef TRAVD_CONFIG_CHOICE
#undef TRAVD_CONFIG_MEMBER

constexpr std::array<std::string_view, 14> kTables = {"normals", "grid",  "label",  "fuse", "replay", "daemon", "threads",
                                                       "kinect",  "can",   "pose",   "odometry", "shm", "udp", "status"};

// Messages name both keys, since the error is reported at whichever the file sets.
const std::array kRelations = {
    Relation{{"normals.min_half_window_px", "normals.max_half_window_px"},
             [](const TravdConfig& c) -> std::string {
               if (c.normals.min_half_window_px <= c.normals.max_half_window_px) return {};
               return "normals.min_half_window_px (" + std::to_string(c.normals.min_half_window_px) +
                      ") must be <= normals.max_half_window_px (" + std::to_string(c.normals.max_half_window_px) +
                      ")";
             }},
    Relation{{"normals.min_depth_m", "normals.max_depth_m"},
             [](const TravdConfig& c) -> std::string {
               if (c.normals.min_depth_m < c.normals.max_depth_m) return {};
               return "normals.min_depth_m (" + format_number(c.normals.min_depth_m) +
                      " m) must be < normals.max_depth_m (" + format_number(c.normals.max_depth_m) + " m)";
             }},
    Relation{{"label.step_radius_m", "grid.cell_m"},
             [](const TravdConfig& c) -> std::string {
               // The labeller visits every column within the radius for every
               // kept cell; beyond 16 cells the cost explodes for no benefit.
               if (c.label.step_radius_m <= 16.0 * c.grid.cell_m) return {};
               return "label.step_radius_m (" + format_number(c.label.step_radius_m) +
                      " m) must be <= 16 * grid.cell_m (" + format_number(16.0 * c.grid.cell_m) + " m)";
             }},
    Relation{{"fuse.unknown_band", "fuse.max_probability"},
             [](const TravdConfig& c) -> std::string {
               // Otherwise a clamped cell could never leave "unknown".
               if (0.5 + c.fuse.unknown_band < c.fuse.max_probability) return {};
               return "0.5 + fuse.unknown_band (" + format_number(0.5 + c.fuse.unknown_band) +
                      ") must be < fuse.max_probability (" + format_number(c.fuse.max_probability) +
                      "), else no cell can become non-traversable";
             }},
    Relation{{"fuse.unknown_band", "fuse.min_probability"},
             [](const TravdConfig& c) -> std::string {
               if (0.5 - c.fuse.unknown_band > c.fuse.min_probability) return {};
               return "0.5 - fuse.unknown_band (" + format_number(0.5 - c.fuse.unknown_band) +
                      ") must be > fuse.min_probability (" + format_number(c.fuse.min_probability) +
                      "), else no cell can become traversable";
             }},
    Relation{{"pose.camera_pitch_down_min_deg", "pose.camera_pitch_down_max_deg"},
             [](const TravdConfig& c) -> std::string {
               const pose::MountLimits& m = c.pose.mount_limits;
               if (m.camera_pitch_down_min_deg < m.camera_pitch_down_max_deg) return {};
               return "pose.camera_pitch_down_min_deg (" + format_number(m.camera_pitch_down_min_deg) +
                      " deg) must be < pose.camera_pitch_down_max_deg (" + format_number(m.camera_pitch_down_max_deg) +
                      " deg)";
             }},
    Relation{{"odometry.min_inlier_share", "odometry.keyframe_min_inlier_share"},
             [](const TravdConfig& c) -> std::string {
               if (c.odometry.min_inlier_share <= c.odometry.keyframe_min_inlier_share) return {};
               return "odometry.min_inlier_share (" + format_number(c.odometry.min_inlier_share) +
                      ") must be <= odometry.keyframe_min_inlier_share (" +
                      format_number(c.odometry.keyframe_min_inlier_share) + ")";
             }},
    Relation{{"kinect.initial_backoff_s", "kinect.max_backoff_s"},
             [](const TravdConfig& c) -> std::string {
               if (c.kinect.initial_backoff_s <= c.kinect.max_backoff_s) return {};
               return "kinect.initial_backoff_s (" + format_number(c.kinect.initial_backoff_s) +
                      " s) must be <= kinect.max_backoff_s (" + format_number(c.kinect.max_backoff_s) + " s)";
             }},
    Relation{{"daemon.gravity", "daemon.source"},
             [](const TravdConfig& c) -> std::string {
               const auto needs = [&](GravitySourceKind gravity, DepthSourceKind source) -> std::string {
                 if (c.daemon.gravity != gravity || c.daemon.source == source) return {};
                 return "daemon.gravity = " + quoted(name_of(gravity)) + " needs daemon.source = " +
                        quoted(name_of(source)) + " (got " + quoted(name_of(c.daemon.source)) + ")";
               };
               const std::string replay = needs(GravitySourceKind::kReplay, DepthSourceKind::kReplay);
               return replay.empty() ? needs(GravitySourceKind::kKinect, DepthSourceKind::kKinect) : replay;
             }},
    Relation{{"daemon.gravity_fallback", "daemon.source"},
             [](const TravdConfig& c) -> std::string {
               if (c.daemon.gravity_fallback != GravityFallback::kKinect || c.daemon.source == DepthSourceKind::kKinect) {
                 return {};
               }
               return "daemon.gravity_fallback = \"kinect\" needs daemon.source = \"kinect\" (got " +
                      quoted(name_of(c.daemon.source)) + ")";
             }},
    Relation{{"pose.source", "daemon.source"},
             [](const TravdConfig& c) -> std::string {
               if (c.pose.source != pose::PoseSourceKind::kReplay || c.daemon.source == DepthSourceKind::kReplay) {
                 return {};
               }
               return "pose.source = \"replay\" needs daemon.source = \"replay\" (got " +
                      quoted(name_of(c.daemon.source)) + "); use \"udp\" or \"none\" with a live camera";
             }},
};

}  // namespace

std::span<const std::string_view> tables() { return kTables; }
std::span<const Field> fields() { return kFields; }
std::span<const Relation> relations() { return kRelations; }
std::span<const Relation> daemon_relations() { return kDaemonRelations; }

}  // namespace travd::config_table
