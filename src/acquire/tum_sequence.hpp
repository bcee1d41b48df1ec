// Reader for depth sequences in the TUM RGB-D benchmark layout.
//
// A sequence directory holds:
//   depth.txt          required; "timestamp relative/path.png" per line, '#'
//                      comments and blank lines allowed, timestamps (seconds)
//                      strictly increasing.
//   depth PNGs         16-bit grey, depth_units_per_m() units per metre
//                      (default 5000), 0 = no measurement.
//   groundtruth.txt    optional; "timestamp tx ty tz qx qy qz qw": the camera
//                      optical frame (x right, y down, z forward) in the world
//                      frame, world z up.
//   accelerometer.txt  optional; "timestamp ax ay az": specific force in the
//                      camera optical frame, m/s^2. A resting sensor reads
//                      +9.81 m/s^2 pointing up, so gravity = -a.
//   calibration.txt    optional; one data line "fx fy cx cy [depth_scale]".
//                      Without it: Intrinsics::kinect_default at the first
//                      depth image's size, 5000 units per metre.
//
// Poses and accelerometer samples are attached to each depth frame by nearest
// timestamp within max_time_difference_s (else none).
//
// Contract: open() parses every text file strictly and reads the first depth
// image (for its size); any defect throws InputError "path:line: ...". Pose
// quaternions within 1e-2 of unit length are normalised, others refused.
// load_depth() reads one PNG into caller-owned buffers that are reused, so a
// replay loop does not allocate after the first frame (libpng aside).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/png.hpp"

namespace travd {

inline constexpr double kTumDepthUnitsPerM = 5000.0;

struct TumFrame {
  double timestamp_s = 0.0;
  std::string depth_path;  // the sequence directory joined with depth.txt's path, or absolute
  int depth_txt_line = 0;  // for messages about this frame
  std::optional<CameraToMap> camera_to_world;
  std::optional<Eigen::Vector3d> gravity_cam;  // = -specific force of the nearest sample
};

class TumSequence {
 public:
  // max_time_difference_s must be finite and >= 0 (std::invalid_argument).
  static TumSequence open(const std::string& dir, double max_time_difference_s = 0.05);

  [[nodiscard]] const Intrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] double depth_units_per_m() const { return depth_units_per_m_; }
  [[nodiscard]] std::size_t size() const { return frames_.size(); }
  // i < size(), else std::out_of_range.
  [[nodiscard]] const TumFrame& frame(std::size_t i) const { return frames_.at(i); }
  // groundtruth.txt / accelerometer.txt were present (a frame may still have
  // no sample within the time tolerance).
  [[nodiscard]] bool has_poses() const { return has_poses_; }
  [[nodiscard]] bool has_accelerometer() const { return has_accelerometer_; }
  [[nodiscard]] const std::string& directory() const { return directory_; }

  // Throws InputError naming the PNG when it is missing, unreadable, not
  // 16-bit grey, or of a size other than the sequence's.
  void load_depth(std::size_t i, DepthImage& out, Gray16Image& scratch) const;

 private:
  TumSequence() = default;

  std::string directory_;
  Intrinsics intrinsics_;
  double depth_units_per_m_ = kTumDepthUnitsPerM;
  std::vector<TumFrame> frames_;
  bool has_poses_ = false;
  bool has_accelerometer_ = false;
};

// Metres from raw depth units (0 stays 0 = invalid). out is resized only when
// its size differs. units_per_m must be > 0 (std::invalid_argument).
void depth_from_gray16(const Gray16Image& raw, double units_per_m, DepthImage& out);

}  // namespace travd
