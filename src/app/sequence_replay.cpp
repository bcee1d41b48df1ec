#include "app/sequence_replay.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>

#include "app/sequence_odometry.hpp"
#include "core/error.hpp"
#include "core/geometry.hpp"

namespace travd::app {
namespace {

// How far the frame's accelerometer is from the vertical of the pose it is
// fused at (ground truth or travd's odometry): the worst is reported, the
// first few beyond the limit are warned about with their depth.txt line.
void check_gravity(const TumSequence& sequence, const TumFrame& frame, const CameraToMap& camera_to_map,
                   const TravdConfig& config, SequenceReplayResult& result) {
  if (!frame.gravity_cam) return;
  const double deg = gravity_disagreement_deg(camera_to_map, *frame.gravity_cam);
  result.worst_gravity_deg = std::max(result.worst_gravity_deg, deg);
  if (deg > config.replay.max_gravity_disagreement_deg && result.gravity_warnings++ < 3) {
    std::fprintf(stderr,
                 "travd: warning: %s/depth.txt:%d: accelerometer disagrees with the pose's vertical by %.1f deg "
                 "(limit %.1f)\n",
                 sequence.directory().c_str(), frame.depth_txt_line, deg, config.replay.max_gravity_disagreement_deg);
  }
}

// The frame's camera-to-map transform, or InputError naming its line.
CameraToMap pose_of(const TumSequence& sequence, const TumFrame& frame, const TravdConfig& config) {
  if (!sequence.has_poses()) {
    const auto aligned = frame.gravity_cam ? camera_to_map_from_gravity(*frame.gravity_cam) : std::nullopt;
    if (!aligned) {
      throw InputError(sequence.directory() + "/depth.txt", frame.depth_txt_line,
                       "frame has no usable accelerometer sample to align it with gravity");
    }
    return *aligned;
  }
  if (!frame.camera_to_world) {
    throw InputError(sequence.directory() + "/depth.txt", frame.depth_txt_line,
                     "frame at t=" + std::to_string(frame.timestamp_s) + " has no ground-truth pose within " +
                         std::to_string(config.replay.max_time_difference_s) + " s");
  }
  return *frame.camera_to_world;
}

}  // namespace

SequenceReplayResult replay_sequence(const TumSequence& sequence, const TravdConfig& config, Engine& engine,
                                     std::size_t frame_count, const AfterFrame& after_frame,
                                     const ReplayPoseOptions& pose) {
  const bool icp = pose.source == ReplayPose::kIcp;
  if (!icp && !sequence.has_poses() && !sequence.has_accelerometer()) {
    throw InputError(sequence.directory(),
                     "neither groundtruth.txt nor accelerometer.txt: cannot align the map with gravity");
  }
  std::optional<SequenceOdometry> odometry;
  if (icp) odometry.emplace(sequence, config, engine.intrinsics(), pose.odometry_prior);
  SequenceReplayResult result;
  DepthImage depth;
  TumSequence::LoadScratch scratch;
  for (std::size_t i = 0; i < std::min(frame_count, sequence.size()); ++i) {
    try {
      const TumFrame frame = sequence.frame(i);
      CameraToMap camera_to_map;
      if (icp) {
        sequence.load_depth(i, depth, scratch);
        const OdometryResult r = odometry->track(i, engine.compute_normals(depth));
        if (r.status == OdometryStatus::kLost) continue;  // not fused: its pose is only a prediction
        camera_to_map = r.camera_to_map;
        (void)engine.label_and_fuse(camera_to_map);
      } else {
        camera_to_map = pose_of(sequence, frame, config);
        sequence.load_depth(i, depth, scratch);
        (void)engine.process(depth, camera_to_map);
      }
      // Without ground truth (and without icp) the pose came from this very
      // accelerometer: nothing to compare.
      if (icp || sequence.has_poses()) check_gravity(sequence, frame, camera_to_map, config, result);
      ++result.processed;
      result.trajectory.push_back({frame.timestamp_s, camera_to_map});
      if (after_frame) after_frame(i, engine, camera_to_map);
    } catch (const InputError& e) {
      // A bad frame costs that frame, not the map built so far.
      ++result.bad_frames;
      std::fprintf(stderr, "travd: frame %zu skipped: %s\n", i, e.what());
    }
  }
  if (result.gravity_warnings > 3) {
    std::fprintf(stderr, "travd: warning: %zu frames in all with accelerometer/pose disagreement > %.1f deg\n",
                 result.gravity_warnings, config.replay.max_gravity_disagreement_deg);
  }
  if (odometry) {
    result.odometry_keyframes = odometry->keyframes();
    result.odometry_flagged = odometry->flagged();
    result.odometry_lost = odometry->lost();
  }
  return result;
}

}  // namespace travd::app
