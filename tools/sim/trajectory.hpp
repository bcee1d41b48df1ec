// The simulated robot's drive: constant speed along a straight line, a
// circular arc (constant turn rate) or a chain of arcs and straights (turn
// segments), with a depth camera rigidly mounted at a fixed height and pitch.
//
// Contract: world frame z up, metres, seconds. The robot's heading is measured
// from world +x towards +y. Poses are the camera optical frame (x right, y
// down, z forward) in the world, i.e. p_world = pose * p_camera. The specific
// force is what an accelerometer at the camera measures, in the camera frame:
// kinematic acceleration minus gravity, so a sensor at rest reads 9.81 m/s^2
// pointing up. Pure functions of the configuration and time.
#pragma once

#include <vector>

#include "core/types.hpp"

namespace travd::sim {

inline constexpr double kGravityMps2 = 9.81;

// duration_s of driving at a constant turn rate (0: straight).
struct TurnSegment {
  double duration_s = 0.0;
  double turn_rate_deg_s = 0.0;
};

struct TrajectoryConfig {
  Eigen::Vector2d start_xy_m = Eigen::Vector2d::Zero();
  double start_heading_deg = 0.0;
  double ground_z_m = 0.0;  // level of the surface the robot drives on
  double speed_mps = 0.3;
  double turn_rate_deg_s = 0.0;  // > 0 turns left; after the segments, or throughout without them
  std::vector<TurnSegment> segments;  // driven first, in order
  double camera_height_m = 0.55;  // above ground_z_m
  double camera_pitch_down_deg = 20.0;
  double rate_hz = 30.0;
  double start_time_s = 1700000000.0;  // first frame's timestamp (TUM files use Unix time)
};

struct TrajectorySample {
  double timestamp_s = 0.0;
  CameraToMap camera_to_world = CameraToMap::Identity();
  Eigen::Vector3d specific_force_cam_mps2 = Eigen::Vector3d::Zero();  // noise-free
};

// Seconds since the first frame of frame index frame.
double frame_elapsed_s(const TrajectoryConfig& config, int frame);

// The camera at elapsed time elapsed_s.
TrajectorySample trajectory_at(const TrajectoryConfig& config, double elapsed_s);

// Orientation of the camera optical frame in the world for a heading and pitch.
Eigen::Matrix3d camera_rotation(double heading_rad, double pitch_down_rad);

}  // namespace travd::sim
