// Signed axis permutations: how a sensor that is mounted square to the camera
// is turned, written the way a config file says it ("z,-x,-y" = the sensor's
// x axis is the camera's z, its y the camera's -x, its z the camera's -y).
//
// Purpose: the config loader reads [can] imu_axes_in_camera and [kinect]
// accel_axes_in_camera into the rotation the subsystems use, and writes the
// rotation back as the same text, so the subsystems only ever see a
// validated Eigen::Matrix3d.
//
// Contract: pure functions. Column i of the rotation is the camera-frame
// direction of sensor axis i (so it takes sensor-frame vectors into the
// camera frame). Text is three comma-separated axes x, y, z, each once, each
// optionally signed, blanks ignored; a reflection (determinant -1) is refused.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

namespace travd {

// "" when text is a usable permutation (rotation set), else why not.
std::string parse_axis_permutation(const std::string& text, Eigen::Matrix3d& rotation);

// The rotation text describes; throws InputError (file() = what) otherwise.
Eigen::Matrix3d rotation_from_axes(const std::string& text, const std::string& what);

// The text of a signed permutation rotation ("-x,-y,z"), the inverse of
// parse_axis_permutation; nullopt when rotation is not one.
std::optional<std::string> axes_from_rotation(const Eigen::Matrix3d& rotation);

}  // namespace travd
