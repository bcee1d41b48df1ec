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

namespace travd::daemon {

struct GravityChoice {
  std::optional<Eigen::Vector3d> gravity_cam;
  bool stale = true;
  bool from_fallback = false;
};

GravityChoice choose_gravity(const GravityEstimate& imu, const std::optional<Eigen::Vector3d>& source_gravity_cam,
                             bool fallback_to_source) noexcept;

}  // namespace travd::daemon
