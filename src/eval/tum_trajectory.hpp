// TUM RGB-D trajectory files: "timestamp tx ty tz qx qy qz qw" per line,
// '#' comments and blank lines allowed (the benchmark's format, as written by
// `travd odometry`, the simulator's odometry.txt and read by the scorer).
//
// Contract: this is the eval library's only I/O. read_tum_trajectory() parses
// strictly: a line with other than 8 fields, a non-number, a timestamp that
// does not increase, or a quaternion farther than 1e-2 from unit length throws
// InputError "path:line: ..."; quaternions are normalised. Writing uses
// format_tum_pose() for every line (qw >= 0), so all writers agree.
#pragma once

#include <string>

#include "eval/trajectory_score.hpp"

namespace travd {

// "t tx ty tz qx qy qz qw" without a newline: 6 decimals for time (µs),
// 7 for metres (0.1 µm), 9 for the quaternion.
[[nodiscard]] std::string format_tum_pose(double timestamp_s, const Eigen::Isometry3d& pose);

[[nodiscard]] Trajectory read_tum_trajectory(const std::string& path);

// Writes header_comment (each line prefixed "# ") then one line per pose.
// Throws InputError naming the file when it cannot be written.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory, const std::string& header_comment);

}  // namespace travd
