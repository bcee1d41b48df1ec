// Which gravity a frame is labelled with, when the IMU is the primary source
// and the depth source (Kinect accelerometer) may stand in for it.
//
// Contract (pure; the acquisition thread calls it once per frame):
//  - a fresh, usable IMU estimate wins;
//  - otherwise, with the fallback enabled and a reading from the source, the
//    source's reading is used, flagged stale (the IMU is the trusted one, so
//    the map is degraded while it is silent);
//  - otherwise the IMU's last usable value is held, flagged stale;
//  - otherwise there is no gravity (the frame cannot be placed without a
//    pose that carries its own), flagged stale.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "acquire/xsens_can.hpp"
#include "core/geometry.hpp"
#include "pose/camera_pose.hpp"

namespace travd::daemon {

struct GravityChoice {
  std::optional<Eigen::Vector3d> gravity_cam;
  bool stale = true;
  bool from_fallback = false;
};

// Where the gravity a frame is labelled with came from, for the status.
enum class GravityOrigin : std::uint8_t {
  kNone,            // no gravity
  kImu,             // the IMU, fresh
  kImuHeld,         // the IMU's last value, held while it is stale
  kSource,          // the depth source's own (replay accelerometer.txt, Kinect accelerometer)
  kSourceFallback,  // the Kinect accelerometer standing in for a stale IMU
};
[[nodiscard]] const char* to_string(GravityOrigin origin) noexcept;
[[nodiscard]] GravityOrigin origin_of(const GravityChoice& choice) noexcept;

GravityChoice choose_gravity(const GravityEstimate& imu, const std::optional<Eigen::Vector3d>& source_gravity_cam,
                             bool fallback_to_source) noexcept;

// The plausibility guard: what attitude the mount allows the camera (the
// [pose] camera_pitch_down_* / camera_roll_max_deg keys, pose/camera_pose.hpp).
// Labelling with gravity outside it would call the floor a wall (or a wall
// floor), so the caller does not use it and flags the map instead.
using MountLimits = pose::MountLimits;

enum class GravityVerdict : std::uint8_t {
  kPlausible,
  kUpsideDown,        // |roll| beyond the limit and beyond 90 deg
  kRollOutOfRange,    // |roll| beyond the limit
  kPitchOutOfRange,   // pitch below the horizon outside [min, max]
  kUnusable,          // zero or non-finite vector
};
[[nodiscard]] const char* to_string(GravityVerdict verdict) noexcept;

struct GravityCheck {
  GravityVerdict verdict = GravityVerdict::kUnusable;
  CameraTilt tilt;
  [[nodiscard]] bool plausible() const noexcept { return verdict == GravityVerdict::kPlausible; }
};

GravityCheck check_gravity_against_mount(const Eigen::Vector3d& gravity_cam, const MountLimits& limits) noexcept;

}  // namespace travd::daemon
