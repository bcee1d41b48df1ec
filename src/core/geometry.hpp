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

}  // namespace travd
