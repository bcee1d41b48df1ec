// What a Kinect v1 is, as far as geometry goes: its depth camera's intrinsics
// and the axes of its accelerometer, the defaults of the [kinect] config.
//
// Depth intrinsics. libfreenect's 11-bit depth (FREENECT_DEPTH_11BIT) is the IR
// camera's own image, not registered to the colour camera, so the colour
// camera's 525 px focal length (right for the TUM recordings, whose depth is
// registered to colour) stretches every lateral coordinate by ~13 %. The
// default is N. Burrus's published IR-camera calibration of the Kinect v1
// (fx 594.214, fy 591.040, cx 339.308, cy 242.739 at 640x480), the one most
// Kinect v1 software ships; TUM's freiburg1 depth camera calibration (591.1,
// 590.1, 331.0, 234.0) is within 1 % of it. A particular Kinect is best
// calibrated on its own IR image (README, "Kinect calibration").
//
// Accelerometer axes. freenect_get_mks_accel reports specific force in axes
// (-x, -y, +z) of the depth camera's optical frame (x right, y down, z
// forward): a level Kinect at rest reads about (0, +9.8, 0). Established on a
// real Kinect v1: the TUM freiburg1_xyz recording holds its accelerometer
// beside motion-capture poses; through this mapping its readings agree with
// the motion-capture vertical to 2.2 deg (median over the frames, after
// removing the motion-capture frame's own 4.3 deg tilt; 4.3 deg without),
// while 22 of the 23 other axis mappings miss by more than 45 deg
// (tests/kinect/test_kinect_calibration.cpp).
//
// Contract: header-only, constants and pure functions.
#pragma once

#include <Eigen/Core>

#include "core/types.hpp"

namespace travd::kinect {

// As a signed axis permutation (config syntax, src/config): column i of the
// rotation is the camera-frame direction of accelerometer axis i.
inline constexpr const char* kAccelAxesInCamera = "-x,-y,z";

inline constexpr double kIrFxPx = 594.214;
inline constexpr double kIrFyPx = 591.040;
inline constexpr double kIrCxPx = 339.308;
inline constexpr double kIrCyPx = 242.739;

// The default IR intrinsics at libfreenect's 640x480.
inline Intrinsics ir_intrinsics_default() {
  Intrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = kIrFxPx;
  k.fy_px = kIrFyPx;
  k.cx_px = kIrCxPx;
  k.cy_px = kIrCyPx;
  return k;
}

// Gravity (pointing down, camera optical frame) from an accelerometer reading
// of specific force in the sensor's axes: gravity is the opposite of the
// specific force a resting sensor measures.
inline Eigen::Vector3d gravity_cam_from_accel(const Eigen::Matrix3d& accel_to_camera,
                                              const Eigen::Vector3d& accel_mps2) {
  return -(accel_to_camera * accel_mps2);
}

}  // namespace travd::kinect
