// Fusing a recorded TUM-layout sequence on one thread: the loop behind
// `travd replay`, as a function that tests can call too (tests/daemon checks
// that the daemon, fed the same sequence, publishes the same map).
//
// Pose of each frame, by ReplayPose:
//  - kSequence: the sequence's ground truth when it has poses (a frame without
//    one within replay.max_time_difference_s is a bad frame), else the frame's
//    accelerometer alone (camera at the origin, gravity aligned). Frames whose
//    accelerometer disagrees with the pose's vertical by more than
//    replay.max_gravity_disagreement_deg are reported (first three, then a count).
//  - kIcp: travd's depth odometry (sequence_odometry.hpp: its start pose and
//    priors), optionally with another trajectory as the motion prior. As in
//    the daemon, a degenerate frame is fused (and counted), a lost frame is
//    not (the odometry restarts its model; the map is kept).
//
// Contract: a bad frame (no pose, unreadable PNG) is skipped, named on stderr
// with its depth.txt line, and counted; the map of the good frames is kept.
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <string>

#include "acquire/tum_sequence.hpp"
#include "config/config.hpp"
#include "eval/trajectory_score.hpp"
#include "pipeline/engine.hpp"

namespace travd::app {

enum class ReplayPose : std::uint8_t { kSequence, kIcp };

struct ReplayPoseOptions {
  ReplayPose source = ReplayPose::kSequence;
  Trajectory odometry_prior;  // kIcp: a TUM camera trajectory as the motion prior (empty: none)
};

struct SequenceReplayResult {
  std::size_t processed = 0;  // fused
  std::size_t bad_frames = 0;
  // The accelerometer against the vertical of each fused frame's pose (the
  // ground truth's, or with kIcp travd's own): frames beyond
  // replay.max_gravity_disagreement_deg, and the worst angle.
  std::size_t gravity_warnings = 0;
  double worst_gravity_deg = 0.0;
  Trajectory trajectory;  // the pose of every fused frame
  // kIcp: frames the odometry flagged, "status (reason)" -> count; lost ones were not fused.
  std::size_t odometry_keyframes = 0;
  std::size_t odometry_lost = 0;
  std::map<std::string, std::size_t> odometry_flagged;
};

// Called after each fused frame with its index, the engine (labels, normals)
// and the frame's pose.
using AfterFrame = std::function<void(std::size_t index, const Engine& engine, const CameraToMap& camera_to_map)>;

// Fuses frames [0, frame_count) into engine's map. Throws InputError when the
// sequence has neither poses nor accelerometer.
SequenceReplayResult replay_sequence(const TumSequence& sequence, const TravdConfig& config, Engine& engine,
                                     std::size_t frame_count, const AfterFrame& after_frame = {},
                                     const ReplayPoseOptions& pose = {});

}  // namespace travd::app
