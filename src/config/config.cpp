#include "config/config.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <type_traits>
#include <variant>

#include <toml++/toml.h>

#include "core/error.hpp"

namespace travd {
namespace {

// ------------------------------------------------------------ field table
//
// Adding a key = adding one row to kFields (and, for a new table, a struct
// member of TravdConfig); the parser, the range checks, to_toml() and the
// documentation check in the tests all read this table.

using FloatRef = double& (*)(TravdConfig&);
using IntRef = int& (*)(TravdConfig&);
using BoolRef = bool& (*)(TravdConfig&);
using StringRef = std::string& (*)(TravdConfig&);
// An enum key: read and written by name (core/enum_names.hpp).
struct ChoiceRef {
  std::string_view (*get)(const TravdConfig&);
  bool (*set)(TravdConfig&, std::string_view);  // false: not one of the names
  std::string (*choices)(std::string_view separator);
};
using FieldRef = std::variant<FloatRef, IntRef, BoolRef, StringRef, ChoiceRef>;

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

// Numeric interval; open ends are written "(" / ")".
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  [[nodiscard]] bool contains(double v) const {
    const bool above = min_open ? v > min : v >= min;
    const bool below = max_open ? v < max : v <= max;
    return above && below;  // false for NaN
  }
};
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
constexpr Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
constexpr Range open_open(double lo, double hi) { return {lo, hi, true, true}; }

struct Field {
  std::string_view table;
  std::string_view key;
  FieldRef ref;
  Range range;            // numeric keys only; bool and string rows pass {}
  std::string_view unit;  // "" when dimensionless; "octal" for permission bits
  std::string_view doc;
  // string keys: returns "" when the value is usable, else why not.
  std::string (*validate)(const std::string&) = nullptr;
};

// Parses a signed axis permutation ("z,-x,-y") into the rotation whose
// column i is the camera direction of sensor axis i; returns "" or why not.
std::string parse_axes(const std::string& text, Eigen::Matrix3d& rotation) {
  rotation.setZero();
  std::array<bool, 3> used{};
  std::size_t column = 0;
  std::size_t pos = 0;
  const std::string why = "must be three signed axes such as \"x,y,z\" or \"z,-x,-y\", each of x, y, z once, got \"" +
                          text + "\"";
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    std::string token;
    for (std::size_t i = pos; i < end; ++i) {
      if (text[i] != ' ') token += text[i];
    }
    double sign = 1.0;
    if (!token.empty() && (token[0] == '-' || token[0] == '+')) {
      sign = token[0] == '-' ? -1.0 : 1.0;
      token.erase(0, 1);
    }
    if (column >= 3 || token.size() != 1 || token[0] < 'x' || token[0] > 'z') return why;
    const auto axis = static_cast<std::size_t>(token[0] - 'x');
    if (used[axis]) return why;
    used[axis] = true;
    rotation(static_cast<Eigen::Index>(axis), static_cast<Eigen::Index>(column)) = sign;
    ++column;
    pos = end + 1;
  }
  if (column != 3) return why;
  if (rotation.determinant() < 0.0) {
    return "\"" + text + "\" is a reflection, not a rotation (flip the sign of one axis)";
  }
  return {};
}

std::string valid_axes(const std::string& value) {
  Eigen::Matrix3d ignored;
  return parse_axes(value, ignored);
}

std::string valid_shm_name(const std::string& value) {
  // shm_open's portable form: one leading slash, no other, short enough for NAME_MAX.
  if (value.size() < 2 || value.size() > 250 || value[0] != '/' || value.find('/', 1) != std::string::npos) {
    return "must be '/name' (one leading slash, no other, 1..249 characters), got '" + value + "'";
  }
  return {};
}

std::string not_empty(const std::string& value) { return value.empty() ? "must not be empty" : std::string(); }

std::string quoted(std::string_view text) { return "\"" + std::string(text) + "\""; }

// Binds a row to TravdConfig::table.key so the TOML key is the member name by
// construction.
#define TRAVD_CONFIG_KEY(table, key) \
  #table, #key, &member_of<&TravdConfig::table, &decltype(TravdConfig::table)::key>
// A key of a struct nested in the table's struct (e.g. [pose] mount.camera_x_m).
#define TRAVD_CONFIG_SUBKEY(table, sub, key)                                        \
  #table, #key,                                                                      \
      &member_of<&TravdConfig::table, &decltype(TravdConfig::table)::sub,            \
                 &decltype(decltype(TravdConfig::table)::sub)::key>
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
    // [grid]
    Field{TRAVD_CONFIG_KEY(grid, cell_m), closed(0.005, 0.5), "m", "edge of the cubic grid cells and map cells"},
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
    // [fuse]
    Field{TRAVD_CONFIG_KEY(fuse, min_probability), open_open(0.0, 0.5), "",
          "lower clamp of the non-traversable probability; < 0.5 - unknown_band"},
    Field{TRAVD_CONFIG_KEY(fuse, max_probability), open_open(0.5, 1.0), "",
          "upper clamp of the non-traversable probability; > 0.5 + unknown_band"},
    Field{TRAVD_CONFIG_KEY(fuse, unknown_band), closed_open(0.0, 0.5), "",
          "cells within this of probability 0.5 are unknown"},
    Field{TRAVD_CONFIG_KEY(fuse, min_range_m), closed(0.01, 10.0), "m",
          "ranges below this are raised to it in the sensor model"},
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
          "camera-frame direction of accelerometer axes x,y,z (signed permutation; a real Kinect v1: -x,-y,z)",
          valid_axes},
    Field{TRAVD_CONFIG_KEY(kinect, fx_px), closed(100.0, 2000.0), "px", "IR depth camera focal length x (640x480)"},
    Field{TRAVD_CONFIG_KEY(kinect, fy_px), closed(100.0, 2000.0), "px", "IR depth camera focal length y (640x480)"},
    Field{TRAVD_CONFIG_KEY(kinect, cx_px), closed(0.0, 639.0), "px", "IR depth camera principal point x"},
    Field{TRAVD_CONFIG_KEY(kinect, cy_px), closed(0.0, 479.0), "px", "IR depth camera principal point y"},
    // [can]
    Field{TRAVD_CONFIG_KEY(can, interface), {}, "", "SocketCAN interface of the IMU", not_empty},
    Field{TRAVD_CONFIG_KEY(can, stale_after_s), open_closed(0.0, 60.0), "s",
          "no IMU gravity for this long: gravity stale, map degraded"},
    Field{TRAVD_CONFIG_KEY(can, acceleration_id), closed(0, 0x7FF), "", "11-bit id of Acceleration (Xsens 0x034)"},
    Field{TRAVD_CONFIG_KEY(can, quaternion_id), closed(0, 0x7FF), "", "11-bit id of Quaternion (Xsens 0x021)"},
    Field{TRAVD_CONFIG_KEY(can, sample_time_id), closed(0, 0x7FF), "", "11-bit id of SampleTime (Xsens 0x005)"},
    Field{TRAVD_CONFIG_KEY(can, status_word_id), closed(0, 0x7FF), "", "11-bit id of StatusWord (Xsens 0x011)"},
    Field{TRAVD_CONFIG_KEY(can, acceleration_mps2_per_lsb), open_closed(0.0, 1.0), "m/s^2",
          "acceleration scale (Xsens 2^-8)"},
    Field{TRAVD_CONFIG_KEY(can, quaternion_per_lsb), open_closed(0.0, 1.0), "", "quaternion scale (Xsens 1/32767)"},
    Field{TRAVD_CONFIG_KEY(can, imu_axes_in_camera), {}, "",
          "camera-frame direction of IMU axes x,y,z (signed permutation)", valid_axes},
    Field{TRAVD_CONFIG_KEY(can, acceleration_time_constant_s), open_closed(0.0, 60.0), "s",
          "low-pass time constant of gravity from acceleration"},
    Field{TRAVD_CONFIG_KEY(can, require_filter_valid), {}, "",
          "ignore quaternions while the IMU's StatusWord says its filter is not valid"},
    // [pose]
    Field{TRAVD_CONFIG_CHOICE(pose, source), {}, "",
          "camera pose: the replay's ground truth, base odometry over UDP, none (gravity only), travd's depth odometry (icp), or it refining the UDP odometry (icp+udp)"},
    Field{TRAVD_CONFIG_KEY(pose, udp_listen_host), {}, "", "numeric address the odometry receiver binds", not_empty},
    Field{TRAVD_CONFIG_KEY(pose, udp_port), closed(1, 65535), "", "UDP port of the odometry receiver"},
    Field{TRAVD_CONFIG_KEY(pose, max_interpolation_gap_s), closed(0.0, 10.0), "s",
          "largest gap between two odometry samples still interpolated"},
    Field{TRAVD_CONFIG_KEY(pose, max_extrapolation_s), closed(0.0, 10.0), "s",
          "furthest a frame may lie beyond the newest odometry sample"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_x_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, forward"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_y_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, left"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_z_m), closed(-10.0, 10.0), "m", "camera centre in the base frame, up"},
    Field{TRAVD_CONFIG_SUBKEY(pose, mount, camera_yaw_deg), closed(-180.0, 180.0), "deg",
          "heading of the camera's horizontal forward relative to base x"},
    Field{TRAVD_CONFIG_KEY(pose, camera_pitch_down_min_deg), closed(-90.0, 90.0), "deg",
          "least pitch below the horizon the mount allows; gravity implying less is not used"},
    Field{TRAVD_CONFIG_KEY(pose, camera_pitch_down_max_deg), closed(-90.0, 90.0), "deg",
          "greatest pitch below the horizon the mount allows"},
    Field{TRAVD_CONFIG_KEY(pose, camera_roll_max_deg), closed(0.0, 180.0), "deg",
          "greatest roll about the optical axis the mount allows (upside down = 180)"},
    // [odometry]: the depth odometry (pose.source = "icp" / "icp+udp"; odometry/odometry_config.hpp)
    Field{TRAVD_CONFIG_KEY(odometry, finest_stride_px), closed(1, 32), "px", "pixel stride of the finest coarse-to-fine level"},
    Field{TRAVD_CONFIG_KEY(odometry, pyramid_levels), closed(1, 5), "", "coarse-to-fine levels (each coarser one doubles the stride)"},
    Field{TRAVD_CONFIG_KEY(odometry, max_iterations_per_level), closed(1, 100), "", "Gauss-Newton steps per level at most"},
    Field{TRAVD_CONFIG_KEY(odometry, model_stride_px), closed(1, 8), "px", "every n-th keyframe pixel is kept in the model"},
    Field{TRAVD_CONFIG_KEY(odometry, max_correspondence_m), open_closed(0.0, 1.0), "m", "largest point-to-point distance of a pair"},
    Field{TRAVD_CONFIG_KEY(odometry, max_normal_angle_deg), open_closed(0.0, 90.0), "deg", "largest angle between the normals of a pair"},
    Field{TRAVD_CONFIG_CHOICE(odometry, robust_loss), {}, "", "robust weight of the residuals: huber keeps every pair, tukey drops far ones"},
    Field{TRAVD_CONFIG_KEY(odometry, robust_scale_m), open_closed(0.0, 1.0), "m", "scale of the robust weight"},
    Field{TRAVD_CONFIG_KEY(odometry, point_sigma_m), open_closed(0.0, 1.0), "m", "standard deviation of one point-to-plane residual"},
    Field{TRAVD_CONFIG_KEY(odometry, converged_translation_m), closed_open(0.0, 0.01), "m", "a level stops below this update (and the rotation one)"},
    Field{TRAVD_CONFIG_KEY(odometry, converged_rotation_deg), closed_open(0.0, 1.0), "deg", "a level stops below this update (and the translation one)"},
    Field{TRAVD_CONFIG_KEY(odometry, gravity_sigma_deg), closed(-1.0, 90.0), "deg", "sigma of the gravity tilt prior (<= 0: no prior)"},
    Field{TRAVD_CONFIG_KEY(odometry, min_information_eigenvalue), closed_open(0.0, 1.0), "", "scaled information below which a direction is weak (degenerate view)"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_translation_m), open_closed(0.0, 10.0), "m", "motion from the keyframe that makes a new one"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_rotation_deg), open_closed(0.0, 180.0), "deg", "rotation from the keyframe that makes a new one"},
    Field{TRAVD_CONFIG_KEY(odometry, keyframe_min_inlier_share), closed(0.0, 1.0), "", "inlier share below which the frame becomes the keyframe"},
    Field{TRAVD_CONFIG_KEY(odometry, min_inlier_share), closed(0.0, 1.0), "", "inlier share below which tracking is lost; <= keyframe_min_inlier_share"},
    Field{TRAVD_CONFIG_KEY(odometry, min_inliers), closed(6, 10000000), "pairs", "pairs below which tracking is lost"},
    Field{TRAVD_CONFIG_KEY(odometry, max_rms_residual_m), open_closed(0.0, 1.0), "m", "RMS residual above which tracking is lost"},
    Field{TRAVD_CONFIG_KEY(odometry, max_speed_mps), open_closed(0.0, 100.0), "m/s", "camera speed above which a motion is an implausible jump"},
    Field{TRAVD_CONFIG_KEY(odometry, max_rotation_rate_deg_s), open_closed(0.0, 10000.0), "deg/s", "rotation rate above which a motion is an implausible jump"},
    Field{TRAVD_CONFIG_KEY(odometry, min_frame_interval_s), open_closed(0.0, 10.0), "s", "shortest interval the jump rates are computed over"},
    // [shm]
    Field{TRAVD_CONFIG_KEY(shm, enabled), {}, "", "publish the map window in POSIX shared memory"},
    Field{TRAVD_CONFIG_KEY(shm, name), {}, "", "shm_open name of the segment", valid_shm_name},
    Field{TRAVD_CONFIG_KEY(shm, width_cells), closed(1, 8192), "cells", "window width (x), centred on the camera"},
    Field{TRAVD_CONFIG_KEY(shm, height_cells), closed(1, 8192), "cells", "window height (y)"},
    Field{TRAVD_CONFIG_KEY(shm, mode), closed(0, 0777), "octal", "permission bits of the segment"},
    // [udp]
    Field{TRAVD_CONFIG_KEY(udp, enabled), {}, "", "send the map window as UDP datagrams"},
    Field{TRAVD_CONFIG_KEY(udp, host), {}, "", "numeric IPv4/IPv6 address of the motor controller", not_empty},
    Field{TRAVD_CONFIG_KEY(udp, port), closed(1, 65535), "", "its UDP port"},
    Field{TRAVD_CONFIG_KEY(udp, decimation), closed(1, 1000), "", "send every n-th map update"},
    Field{TRAVD_CONFIG_KEY(udp, width_cells), closed(1, 4096), "cells", "window width (x), centred on the camera"},
    Field{TRAVD_CONFIG_KEY(udp, height_cells), closed(1, 4096), "cells", "window height (y)"},
    // [status]
    Field{TRAVD_CONFIG_KEY(status, enabled), {}, "", "serve the diagnostics socket"},
    Field{TRAVD_CONFIG_KEY(status, socket_path), {}, "", "path of the Unix stream socket", not_empty},
    Field{TRAVD_CONFIG_KEY(status, socket_mode), closed(0, 0777), "octal", "permission bits of the socket file"},
    Field{TRAVD_CONFIG_KEY(status, max_clients), closed(1, 1024), "", "clients served at once"},
};

#undef TRAVD_CONFIG_KEY

constexpr std::array<std::string_view, 14> kTables = {"normals", "grid",  "label",  "fuse", "replay", "daemon", "threads",
                                                       "kinect",  "can",   "pose",   "odometry", "shm", "udp", "status"};

// A relation between keys; violation() returns "" when it holds. The error is
// reported at the first of keys that the file sets.
struct Relation {
  std::array<std::string_view, 2> keys;
  std::string (*violation)(const TravdConfig&);
};

std::string format_number(double value);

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
               if (c.pose.camera_pitch_down_min_deg < c.pose.camera_pitch_down_max_deg) return {};
               return "pose.camera_pitch_down_min_deg (" + format_number(c.pose.camera_pitch_down_min_deg) +
                      " deg) must be < pose.camera_pitch_down_max_deg (" +
                      format_number(c.pose.camera_pitch_down_max_deg) + " deg)";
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

// ------------------------------------------------------------ formatting

// Shortest text that reads back as the same double, always TOML-float shaped.
std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string format_octal(int value) {
  char text[16];
  std::snprintf(text, sizeof text, "0o%o", static_cast<unsigned>(value));
  return text;
}

std::string format_range(const Range& range, bool integer) {
  const auto bound = [integer](double v) {
    return integer ? std::to_string(static_cast<long long>(v)) : format_number(v);
  };
  return std::string(range.min_open ? "(" : "[") + bound(range.min) + ", " + bound(range.max) +
         (range.max_open ? ")" : "]");
}

std::string toml_string(const std::string& value) {
  std::string out = "\"";
  for (const char c : value) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char escape[8];
          std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(c));
          out += escape;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string full_key(const Field& field) { return std::string(field.table) + "." + std::string(field.key); }

std::string known_keys_of(std::string_view table) {
  std::string list;
  for (const Field& field : kFields) {
    if (field.table != table) continue;
    if (!list.empty()) list += ", ";
    list += field.key;
  }
  return list;
}

std::string known_tables() {
  std::string list;
  for (const std::string_view table : kTables) {
    if (!list.empty()) list += ", ";
    list += "[" + std::string(table) + "]";
  }
  return list;
}

// ------------------------------------------------------------ parsing

int line_of(const toml::node& node) { return static_cast<int>(node.source().begin.line); }

// Entries of a TOML table in file order (toml++ keeps them sorted by key), so
// the first error reported is the first in the file.
std::vector<std::pair<std::string_view, const toml::node*>> in_file_order(const toml::table& table) {
  std::vector<std::pair<std::string_view, const toml::node*>> entries;
  for (auto&& [key, node] : table) entries.emplace_back(key.str(), &node);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.second->source().begin;
    const auto& pb = b.second->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return entries;
}

class FieldSetter {
 public:
  FieldSetter(const std::string& source, const Field& field, const toml::node& node, TravdConfig& config)
      : source_(source), field_(field), node_(node), config_(config) {}

  void operator()(FloatRef ref) const {
    double value = 0.0;
    if (const auto* f = node_.as_floating_point()) {
      value = f->get();
    } else if (const auto* i = node_.as_integer()) {
      value = static_cast<double>(i->get());
    } else {
      fail("expected a number, got " + type_name(node_));
    }
    if (!field_.range.contains(value)) {
      fail("must be in " + format_range(field_.range, false) + unit_suffix() + ", got " + format_number(value));
    }
    ref(config_) = value;
  }

  void operator()(IntRef ref) const {
    const auto* i = node_.as_integer();
    if (i == nullptr) {
      fail(node_.is_floating_point() ? "expected an integer, got a float (write it without a decimal point)"
                                     : "expected an integer, got " + type_name(node_));
    }
    const std::int64_t value = i->get();
    if (!field_.range.contains(static_cast<double>(value))) {
      if (field_.unit == "octal") {
        fail("must be permission bits in [0o0, 0o777], got " + (value < 0 || value > 0xFFFF ? std::to_string(value) : format_octal(static_cast<int>(value))));
      }
      fail("must be in " + format_range(field_.range, true) + unit_suffix() + ", got " + std::to_string(value));
    }
    ref(config_) = static_cast<int>(value);  // the range lies within int
  }

  void operator()(BoolRef ref) const {
    const auto* b = node_.as_boolean();
    if (b == nullptr) fail("expected true or false, got " + type_name(node_));
    ref(config_) = b->get();
  }

  void operator()(ChoiceRef ref) const {
    const auto* s = node_.as_string();
    if (s == nullptr) fail("expected a string, got " + type_name(node_));
    if (!ref.set(config_, s->get())) {
      fail("must be one of \"" + ref.choices("\", \"") + "\", got " + toml_string(s->get()));
    }
  }

  void operator()(StringRef ref) const {
    const auto* s = node_.as_string();
    if (s == nullptr) fail("expected a string, got " + type_name(node_));
    const std::string& value = s->get();
    if (field_.validate != nullptr) {
      if (const std::string why = field_.validate(value); !why.empty()) fail(why);
    }
    ref(config_) = value;
  }

 private:
  [[nodiscard]] std::string unit_suffix() const {
    if (field_.unit == "octal") return {};
    return field_.unit.empty() ? std::string() : " " + std::string(field_.unit);
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(source_, line_of(node_), "key '" + full_key(field_) + "': " + message);
  }

  const std::string& source_;
  const Field& field_;
  const toml::node& node_;
  TravdConfig& config_;
};

}  // namespace

TravdConfig parse_config(std::string_view text, const std::string& source_name) {
  toml::table document;
  try {
    document = toml::parse(text, source_name);
  } catch (const toml::parse_error& error) {
    throw InputError(source_name, static_cast<int>(error.source().begin.line),
                     "TOML syntax error: " + std::string(error.description()));
  }

  TravdConfig config;
  std::map<std::string, int, std::less<>> key_lines;  // "table.key" -> line, for relations
  for (const auto& [table_name, table_node] : in_file_order(document)) {
    if (std::find(kTables.begin(), kTables.end(), table_name) == kTables.end()) {
      const std::string what = table_node->is_table() ? "unknown table '[" + std::string(table_name) + "]'"
                                                      : "key '" + std::string(table_name) + "': not inside a table";
      throw InputError(source_name, line_of(*table_node), what + " (known tables: " + known_tables() + ")");
    }
    const toml::table* table = table_node->as_table();
    if (table == nullptr) {
      throw InputError(source_name, line_of(*table_node),
                       "key '" + std::string(table_name) + "': expected a table, got " + type_name(*table_node));
    }
    for (const auto& [key, node] : in_file_order(*table)) {
      const auto field = std::find_if(kFields.begin(), kFields.end(), [&](const Field& f) {
        return f.table == table_name && f.key == key;
      });
      if (field == kFields.end()) {
        throw InputError(source_name, line_of(*node),
                         "key '" + std::string(table_name) + "." + std::string(key) + "': unknown key (known in [" +
                             std::string(table_name) + "]: " + known_keys_of(table_name) + ")");
      }
      std::visit(FieldSetter(source_name, *field, *node, config), field->ref);
      key_lines[full_key(*field)] = line_of(*node);
    }
  }

  for (const Relation& relation : kRelations) {
    const std::string message = relation.violation(config);
    if (message.empty()) continue;
    std::string_view reported = relation.keys[0];
    int line = 0;
    for (const std::string_view key : relation.keys) {
      if (const auto it = key_lines.find(key); it != key_lines.end()) {
        reported = key;
        line = it->second;
        break;
      }
    }
    throw InputError(source_name, line, "key '" + std::string(reported) + "': " + message);
  }
  return config;
}

TravdConfig load_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open config: ") + std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, "cannot read config");
  return parse_config(text, path);
}

std::string to_toml(const TravdConfig& config) {
  TravdConfig effective = config;  // the accessors take a mutable config
  TravdConfig defaults;
  std::string out = "# travd configuration (effective values)\n";
  for (const std::string_view table : kTables) {
    out += "\n[" + std::string(table) + "]\n";
    for (const Field& field : kFields) {
      if (field.table != table) continue;
      std::string value, default_value, range, choices;
      std::visit(
          [&](auto ref) {
            using Ref = decltype(ref);
            if constexpr (std::is_same_v<Ref, FloatRef>) {
              value = format_number(ref(effective));
              default_value = format_number(ref(defaults));
              range = format_range(field.range, false);
            } else if constexpr (std::is_same_v<Ref, IntRef>) {
              if (field.unit == "octal") {
                value = format_octal(ref(effective));
                default_value = format_octal(ref(defaults));
                range = "[0o0, 0o777]";
              } else {
                value = std::to_string(ref(effective));
                default_value = std::to_string(ref(defaults));
                range = format_range(field.range, true);
              }
            } else if constexpr (std::is_same_v<Ref, BoolRef>) {
              value = ref(effective) ? "true" : "false";
              default_value = ref(defaults) ? "true" : "false";
            } else if constexpr (std::is_same_v<Ref, ChoiceRef>) {
              value = toml_string(std::string(ref.get(effective)));
              default_value = toml_string(std::string(ref.get(defaults)));
              choices = ref.choices("/");
            } else {
              value = toml_string(ref(effective));
              default_value = toml_string(ref(defaults));
            }
          },
          field.ref);
      out += "# " + std::string(field.doc) + ".\n# ";
      if (!field.unit.empty() && field.unit != "octal") out += "unit " + std::string(field.unit) + ", ";
      if (!choices.empty()) out += "one of " + choices + ", ";
      if (!range.empty()) out += "range " + range + ", ";
      out += "default " + default_value + "\n" + std::string(field.key) + " = " + value + "\n";
    }
  }
  return out;
}

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const std::string_view table : kTables) {
    for (const Field& field : kFields) {
      if (field.table == table) keys.push_back(full_key(field));
    }
  }
  return keys;
}

Eigen::Matrix3d rotation_from_axes(const std::string& axes, const std::string& what) {
  Eigen::Matrix3d rotation;
  if (const std::string why = parse_axes(axes, rotation); !why.empty()) throw InputError(what, why);
  return rotation;
}

}  // namespace travd
