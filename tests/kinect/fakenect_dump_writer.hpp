// Test helper: writes a fakenect dump (INDEX.txt, a-*, d-*.pgm) of a
// synthetic scene, in the format documented in kinect/fakenect_dump.hpp.
//
// Scene: a fronto-parallel plane at plane_depth_m, i.e. every pixel carries
// the raw disparity nearest to it, except the first invalid_rows rows which
// carry 2047 ("no reading"). The raw value is computed here from the fit
// directly (not through src/kinect) so that tests compare two derivations.
// One accelerometer record precedes the depth frames; frame i has record time
// first_time_s + (i + 1) * frame_period_s and timestamp first_timestamp + i.
#pragma once

#include <libfreenect.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace travd::test {

// A fresh directory under the system temp directory, removed on destruction.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "travd_kinect_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct FakenectScene {
  int depth_frames = 10;
  double frame_period_s = 0.02;
  double first_time_s = 1.0;  // fakenect does not pace after a 0.0 time
  std::uint32_t first_timestamp = 5000;
  double plane_depth_m = 1.5;
  int invalid_rows = 10;
  std::int16_t accel_counts[3] = {100, 800, -150};  // 819 counts per g

  [[nodiscard]] std::uint16_t plane_raw() const {
    return static_cast<std::uint16_t>(std::lround((1.0 / plane_depth_m - 3.3309495161) / -0.0030711016));
  }
};

inline void write_binary(const std::string& path, const void* data, std::size_t bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out) throw std::runtime_error("cannot write " + path);
}

inline std::string depth_file_name(const FakenectScene& scene, int i) {
  char name[96];
  std::snprintf(name, sizeof name, "d-%.6f-%u.pgm", scene.first_time_s + (i + 1) * scene.frame_period_s,
                scene.first_timestamp + static_cast<std::uint32_t>(i));
  return name;
}

// Writes the dump into the existing directory dir; returns the INDEX lines.
inline std::vector<std::string> write_fakenect_dump(const std::string& dir, const FakenectScene& scene) {
  std::vector<std::string> index;

  freenect_raw_tilt_state tilt{};
  tilt.accelerometer_x = scene.accel_counts[0];
  tilt.accelerometer_y = scene.accel_counts[1];
  tilt.accelerometer_z = scene.accel_counts[2];
  char accel_name[64];
  std::snprintf(accel_name, sizeof accel_name, "a-%.6f-%u", scene.first_time_s, scene.first_timestamp);
  write_binary(dir + "/" + accel_name, &tilt, sizeof tilt);
  index.emplace_back(accel_name);

  const std::string header = "P5 640 480 65535\n";
  std::vector<unsigned char> file(header.begin(), header.end());
  const std::uint16_t plane = scene.plane_raw();
  for (int v = 0; v < 480; ++v) {
    const std::uint16_t raw = v < scene.invalid_rows ? std::uint16_t{2047} : plane;
    for (int u = 0; u < 640; ++u) {
      file.push_back(static_cast<unsigned char>(raw & 0xffu));  // little endian
      file.push_back(static_cast<unsigned char>(raw >> 8));
    }
  }
  for (int i = 0; i < scene.depth_frames; ++i) {
    const std::string name = depth_file_name(scene, i);
    write_binary(dir + "/" + name, file.data(), file.size());
    index.push_back(name);
  }

  std::ofstream out(dir + "/INDEX.txt");
  for (const auto& line : index) out << line << '\n';
  if (!out) throw std::runtime_error("cannot write " + dir + "/INDEX.txt");
  return index;
}

}  // namespace travd::test
