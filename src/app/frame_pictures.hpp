// The pictures `travd replay` draws: the final map.png's overlay (the robot
// at its last pose, the path through every fused pose) and, with
// --frames-out DIR, one picture per fused frame so a person can step through
// a drive and see where a label went wrong: on the left the frame's labelled
// depth image (render_frame_labels, the same pixels as --frame-labels), on
// the right the map so far in a window of kFrameMapWindowCells around the
// camera, with the robot, its path and the legend (io/map_picture.hpp).
//
// Contract: every frame picture of one replay has the same size (the window
// is fixed, the depth image's size is the sequence's). Allocates; not for the
// daemon's stage threads.
#pragma once

#include <array>
#include <vector>

#include "core/types.hpp"
#include "io/map_files.hpp"
#include "io/raster_draw.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {

inline constexpr int kFrameMapWindowCells = 200;

// The robot as the pictures draw it: the camera's position and heading.
[[nodiscard]] PlanarPose planar_pose_of(const CameraToMap& camera_to_map);

// The map window around the camera, with the robot and its path drawn over it.
[[nodiscard]] MapPicture map_window_picture(const TraversabilityMap& map, const CameraToMap& camera_to_map,
                                            const std::vector<std::array<double, 2>>& path_m, int pixels_per_cell);

// The frame picture: labelled depth image (left) and the map window (right).
[[nodiscard]] RgbImage frame_picture(const Engine& engine, const CameraToMap& camera_to_map,
                                     const std::vector<std::array<double, 2>>& path_m);

}  // namespace travd::app
