// Turns a simulated TUM-layout sequence into a fakenect dump, so the daemon's
// live Kinect path (libfreenect replaced by Debian's fakenect shim) sees a
// scene with known geometry and a known accelerometer.
//
// Contract:
//  - The sequence must be 640x480 (fakenect's only depth mode). Every depth
//    pixel becomes the nearest 11-bit raw disparity of the Kinect v1 fit in
//    src/kinect/kinect_depth.hpp (metres_to_raw, the inverse of the table the
//    daemon converts through); no depth or a depth the fit cannot represent
//    becomes 2047, the driver's "no reading".
//  - The accelerometer records carry the sequence's specific force (the
//    opposite of its gravity) expressed in the SENSOR's axes: camera vector
//    f_cam = R * f_sensor, R = rotation_from_axes(accel_axes_in_camera) as the
//    daemon's config defines it (column i = camera direction of sensor axis
//    i), so the daemon must apply its configured mapping to get gravity right.
//    By default the sensor axes are a real Kinect v1's
//    (kinect::kAccelAxesInCamera), so a daemon on its default config must
//    read them right.
//    Counts are FREENECT_COUNTS_PER_G per standard gravity, as
//    freenect_get_mks_accel converts them back.
//  - The dump plays depth_frames frames at rate_hz, cycling through the
//    sequence's frames; an accelerometer record precedes every
//    accel_every-th depth frame. Record times start at 1 s (fakenect does not
//    pace after a 0.0 time). Layout: src/kinect/fakenect_dump.hpp.
#pragma once

#include <libfreenect.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "config/config.hpp"
#include "core/types.hpp"
#include "kinect/kinect_calibration.hpp"
#include "kinect/kinect_depth.hpp"

namespace travd::daemon_test {

struct FakenectDumpSpec {
  int depth_frames = 60;
  double rate_hz = 30.0;
  int accel_every = 15;
  Eigen::Matrix3d sensor_to_camera =
      travd::rotation_from_axes(travd::kinect::kAccelAxesInCamera, "kinect::kAccelAxesInCamera");
};

struct FakenectDumpSummary {
  int depth_records = 0;
  int accel_records = 0;
  double valid_pixel_fraction = 0.0;
  Eigen::Vector3d specific_force_cam_mps2 = Eigen::Vector3d::Zero();  // of the first frame
};

inline void write_binary_file(const std::string& path, const void* data, std::size_t bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out) throw std::runtime_error("cannot write " + path);
}

inline FakenectDumpSummary write_fakenect_from_sequence(const std::string& sequence_dir, const std::string& dump_dir,
                                                        const FakenectDumpSpec& spec) {
  constexpr double kStandardGravityMps2 = 9.80665;
  const TumSequence sequence = TumSequence::open(sequence_dir);
  if (sequence.size() == 0) throw std::runtime_error(sequence_dir + ": empty sequence");

  // Every distinct frame once, as a finished PGM file image.
  const std::string header = "P5 640 480 65535\n";
  std::vector<std::vector<unsigned char>> images;
  std::vector<Eigen::Vector3d> forces_cam;
  std::size_t valid = 0, total = 0;
  DepthImage depth;
  TumSequence::LoadScratch scratch;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    sequence.load_depth(i, depth, scratch);
    if (depth.width_px != 640 || depth.height_px != 480) throw std::runtime_error("fakenect needs 640x480 frames");
    std::vector<unsigned char> file(header.begin(), header.end());
    file.reserve(header.size() + 640u * 480u * 2u);
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const int raw_or_none = kinect::metres_to_raw(static_cast<double>(depth.at(u, v)));
        const auto raw = static_cast<std::uint16_t>(raw_or_none < 0 ? kinect::kRawInvalid : raw_or_none);
        valid += raw_or_none >= 0 ? 1u : 0u;
        ++total;
        file.push_back(static_cast<unsigned char>(raw & 0xffu));  // little-endian, as fakenect reads it
        file.push_back(static_cast<unsigned char>(raw >> 8));
      }
    }
    images.push_back(std::move(file));
    const auto& gravity = sequence.frame(i).gravity_cam;
    if (!gravity) throw std::runtime_error(sequence_dir + ": frame without an accelerometer sample");
    forces_cam.push_back(-*gravity);
  }

  FakenectDumpSummary summary;
  summary.valid_pixel_fraction = static_cast<double>(valid) / static_cast<double>(total);
  summary.specific_force_cam_mps2 = forces_cam.front();
  std::vector<std::string> index;
  const double period_s = 1.0 / spec.rate_hz;
  for (int k = 0; k < spec.depth_frames; ++k) {
    const std::size_t source = static_cast<std::size_t>(k) % images.size();
    const double time_s = 1.0 + (k + 1) * period_s;
    const auto timestamp = static_cast<std::uint32_t>(100000 + k * 1000);
    char name[96];
    if (k % spec.accel_every == 0) {
      const Eigen::Vector3d force_sensor = spec.sensor_to_camera.transpose() * forces_cam[source];
      freenect_raw_tilt_state tilt{};
      const auto counts = [&](double mps2) {
        return static_cast<std::int16_t>(std::lround(mps2 / kStandardGravityMps2 * FREENECT_COUNTS_PER_G));
      };
      tilt.accelerometer_x = counts(force_sensor.x());
      tilt.accelerometer_y = counts(force_sensor.y());
      tilt.accelerometer_z = counts(force_sensor.z());
      std::snprintf(name, sizeof name, "a-%.6f-%u", time_s - 0.25 * period_s, timestamp);
      write_binary_file(dump_dir + "/" + name, &tilt, sizeof tilt);
      index.emplace_back(name);
      ++summary.accel_records;
    }
    std::snprintf(name, sizeof name, "d-%.6f-%u.pgm", time_s, timestamp);
    write_binary_file(dump_dir + "/" + name, images[source].data(), images[source].size());
    index.emplace_back(name);
    ++summary.depth_records;
  }
  std::ofstream out(dump_dir + "/INDEX.txt");
  for (const auto& line : index) out << line << '\n';
  if (!out) throw std::runtime_error("cannot write " + dump_dir + "/INDEX.txt");
  return summary;
}

}  // namespace travd::daemon_test
