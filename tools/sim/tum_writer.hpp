// Writes a simulated sequence in the TUM RGB-D layout, so the daemon reads
// simulated and recorded data through the same code:
//   depth/NNNNNN.png    16-bit grey, depth_units_per_m units per metre, 0 = invalid
//   depth.txt           "# ..." header lines, then "timestamp depth/NNNNNN.png"
//   groundtruth.txt     "# ..." header lines, then "timestamp tx ty tz qx qy qz qw"
//                       (the camera optical frame in the world, qw >= 0)
//   accelerometer.txt   "# ..." header lines, then "timestamp ax ay az"
//                       (specific force in the camera optical frame, m/s^2)
//   calibration.txt     "# fx fy cx cy depth_scale", then one line of values
//   odometry.txt        optional (write_odometry()), like groundtruth.txt: a
//                       wheel-odometry-like camera trajectory (wheel_odometry.hpp)
//
// Contract: the constructor creates the directories and opens the files
// (throws InputError naming the path on failure); write_frame() appends one
// frame; finish() flushes and closes (also done by the destructor, which
// swallows errors). Depth beyond what 16 bits hold is written as invalid.
#pragma once

#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace travd::sim {

// "depth/000042.png" for frame 42.
std::string depth_file_name(int frame);

class TumWriter {
 public:
  TumWriter(const std::filesystem::path& out_dir, const Intrinsics& intrinsics, double depth_units_per_m,
            const std::string& description);
  ~TumWriter();
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;

  void write_frame(int frame, double timestamp_s, const DepthImage& depth, const CameraToMap& camera_to_world,
                   const Eigen::Vector3d& specific_force_cam_mps2);
  // Appends one line to odometry.txt (created, with its header, on first use).
  void write_odometry(double timestamp_s, const CameraToMap& camera_to_odometry, const std::string& description);
  void finish();

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  using File = std::unique_ptr<std::FILE, FileCloser>;
  File open(const std::string& name);
  void check(const File& file, const std::string& name);

  std::filesystem::path out_dir_;
  Intrinsics intrinsics_;
  double depth_units_per_m_;
  File depth_list_, groundtruth_, accelerometer_, odometry_;
  std::vector<std::uint16_t> pixels_;
};

}  // namespace travd::sim
