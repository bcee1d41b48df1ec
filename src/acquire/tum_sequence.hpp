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
//
// Memory: the text files are read a line at a time, never whole, and the
// index keeps per frame its timestamp, line, the path as written in depth.txt
// (one shared buffer) and the matched pose and gravity only: about 30 bytes
// plus the path's length per frame, plus 56 / 24 bytes with a pose / gravity
// (a 10^6-line depth.txt: ~60 MB; it was 400 MB when every line was kept).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/png.hpp"

namespace travd {

inline constexpr double kTumDepthUnitsPerM = 5000.0;

// One frame as the index returns it (built on demand: no strings, so
// frame() does not allocate; depth_path() gives the image's path).
struct TumFrame {
  double timestamp_s = 0.0;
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
  // i < size(), else std::out_of_range (both).
  [[nodiscard]] TumFrame frame(std::size_t i) const;
  // The sequence directory joined with depth.txt's path, or the path itself
  // when absolute; the second form reuses out's buffer.
  [[nodiscard]] std::string depth_path(std::size_t i) const;
  void depth_path(std::size_t i, std::string& out) const;
  // groundtruth.txt / accelerometer.txt were present (a frame may still have
  // no sample within the time tolerance).
  [[nodiscard]] bool has_poses() const { return has_poses_; }
  [[nodiscard]] bool has_accelerometer() const { return has_accelerometer_; }
  [[nodiscard]] const std::string& directory() const { return directory_; }

  // Reused buffers of load_depth(): the PNG's pixels and its path.
  struct LoadScratch {
    Gray16Image image;
    std::string path;
  };
  // Throws InputError naming the PNG when it is missing, unreadable, not
  // 16-bit grey, or of a size other than the sequence's.
  void load_depth(std::size_t i, DepthImage& out, LoadScratch& scratch) const;

 private:
  TumSequence() = default;
  struct FrameRecord {
    double timestamp_s;
    std::uint32_t path_begin;  // into paths_; the path ends where the next begins
    std::int32_t depth_txt_line;
    std::int32_t pose = -1;     // into poses_, -1 = none
    std::int32_t gravity = -1;  // into gravity_, -1 = none
  };
  struct PoseRecord {
    Eigen::Quaterniond rotation;
    Eigen::Vector3d translation;
  };
  [[nodiscard]] const FrameRecord& record(std::size_t i) const;

  std::string directory_;
  Intrinsics intrinsics_;
  double depth_units_per_m_ = kTumDepthUnitsPerM;
  std::vector<FrameRecord> frames_;
  std::string paths_;  // every frame's path as written, back to back
  std::vector<PoseRecord> poses_;
  std::vector<Eigen::Vector3d> gravity_;
  bool has_poses_ = false;
  bool has_accelerometer_ = false;
};

// Metres from raw depth units (0 stays 0 = invalid). out is resized only when
// its size differs. units_per_m must be > 0 (std::invalid_argument).
void depth_from_gray16(const Gray16Image& raw, double units_per_m, DepthImage& out);

}  // namespace travd
