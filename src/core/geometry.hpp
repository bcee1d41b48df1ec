// Gravity alignment helpers: turning a gravity vector measured in the camera
// frame into the camera-to-map rotation, and checking a pose against it.
//
// Contract: pure functions, no state. Gravity vectors point down (towards the
// ground), in any units; they are normalised internally. A zero or non-finite
// gravity vector is a caller error (returns std::nullopt / NaN).
#pragma once

#include <optional>

#include "core/types.hpp"

namespace travd {

// Rotation taking camera-frame vectors into a gravity-aligned frame whose +z is
// opposite to gravity and whose +x is the camera's optical axis projected onto
// the horizontal plane (so "forward" is +x). Returns nullopt when gravity is
// unusable or the camera looks straight up or down (forward undefined).
std::optional<Eigen::Matrix3d> gravity_aligned_rotation(const Eigen::Vector3d& gravity_cam);

// Angle between the measured gravity (camera frame, pointing down) and the
// gravity implied by a camera-to-map pose whose map z is up, in degrees.
double gravity_disagreement_deg(const CameraToMap& camera_to_map, const Eigen::Vector3d& gravity_cam);

// The camera's attitude that a gravity vector (camera frame, pointing down)
// implies, in degrees:
//   pitch_down_deg  angle of the optical axis below the horizon, asin(g_z/|g|):
//                   0 level, +90 looking straight down, < 0 looking up;
//   roll_deg        rotation about the optical axis, atan2(g_x, g_y): 0 with
//                   the image upright, > 0 when the camera's right side (+x)
//                   is the lower one, +-180 upside down.
// A level, upright camera has gravity (0, +g, 0): pitch 0, roll 0. NaN for
// an unusable vector.
struct CameraTilt {
  double pitch_down_deg = 0.0;
  double roll_deg = 0.0;
};
CameraTilt camera_tilt_from_gravity(const Eigen::Vector3d& gravity_cam);

// The camera's heading in the map plane (radians from map +x towards +y):
// its optical axis (camera +z) projected onto the map's x-y. What the
// pictures' robot arrow points along. 0 for a camera looking straight down.
double camera_heading_rad(const Eigen::Matrix3d& camera_to_map_rotation);

}  // namespace travd
