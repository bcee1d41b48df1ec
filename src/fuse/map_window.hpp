// Which map cells a published window covers around the robot.
//
// Purpose: the shared-memory output (src/shm), the UDP output (src/udp) and
// the daemon's status snapshot all publish a robot-centred window of the
// TraversabilityMap. They must agree on its cells exactly (tests compare the
// shm and UDP windows cell for cell), so the placement is computed here, once,
// beside the map and the published cell (fuse/cell_summary.hpp), where each of
// them can use it without depending on another.
//
// Contract (pure; no I/O, no allocation):
//  - Window column c, row r is map cell (min_ix + c, min_iy + r). The centre's
//    cell, floor(centre_m / cell_m) per axis, is column width_cells / 2, row
//    height_cells / 2 (integer division: for an even size the centre cell is
//    the upper of the two middle ones).
//  - Saturation, per axis: the centre's cell index is clamped into the int32
//    range (NaN gives 0, +-infinity the limits), then the window is moved, if
//    it has to be, so that every cell of it has an int32 index:
//    INT32_MIN <= min_ix and min_ix + width_cells - 1 <= INT32_MAX.
//  - exact is false when saturation changed the window on either axis (a
//    non-finite centre, or one within a window of the int32 limits). The shm
//    writer refuses such a centre; UDP and the snapshot publish the saturated
//    window.
//  - width_cells, height_cells >= 1; cell_m > 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace travd {

struct WindowPlacement {
  std::int32_t min_ix = 0;
  std::int32_t min_iy = 0;
  bool exact = true;
};

[[nodiscard]] WindowPlacement place_window(double cell_m, const Eigen::Vector2d& centre_m, int width_cells,
                                           int height_cells) noexcept;

}  // namespace travd
