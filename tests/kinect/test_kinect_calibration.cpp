// The default accelerometer mapping on a real Kinect v1: the TUM freiburg1_xyz
// recording holds the Kinect's own accelerometer (its axes) beside
// motion-capture poses of the optical frame. Gravity from the readings
// through kinect::kAccelAxesInCamera must agree with the motion-capture
// vertical, and no other axis mapping may agree better.
//
// Tolerance. Three things separate the two directions besides the mapping:
// the motion-capture world is not exactly gravity aligned (its README says so;
// fitted below at about 4 deg), the camera is hand-held and moving (a 1 m/s^2
// jerk tips specific force by 6 deg; readings are averaged over 0.5 s, which
// leaves part of it), and the accelerometer chip's own bias and mounting
// against the IR camera (1-2 deg on Kinects). So: median <= 6 deg and 95 % of
// frames <= 12 deg against the raw motion-capture vertical (measured: 4.3 and
// 10.4); median <= 4 deg and 95 % <= 9 deg once the world's constant tilt is
// fitted out (2.2 and 7.1). Wrong mappings miss by 90 deg or more, but one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "acquire/tum_sequence.hpp"
#include "config/config.hpp"
#include "kinect/kinect_calibration.hpp"

namespace {

struct TimedReading {
  double t_s = 0.0;
  Eigen::Vector3d accel_mps2;
};

std::vector<TimedReading> read_kinect_accelerometer(const std::string& path) {
  std::ifstream in(path);
  std::vector<TimedReading> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    TimedReading r;
    if (fields >> r.t_s >> r.accel_mps2.x() >> r.accel_mps2.y() >> r.accel_mps2.z()) out.push_back(r);
  }
  return out;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

double quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
}

// One depth frame: its pose and the mean accelerometer reading within 0.25 s.
struct Pairing {
  Eigen::Matrix3d camera_to_world;
  Eigen::Vector3d mean_accel_mps2;
};

std::vector<Pairing> pair_frames(const travd::TumSequence& sequence, const std::vector<TimedReading>& readings) {
  std::vector<Pairing> out;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const travd::TumFrame& frame = sequence.frame(i);
    if (!frame.camera_to_world) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const TimedReading& r : readings) {
      if (std::abs(r.t_s - frame.timestamp_s) <= 0.25) {
        sum += r.accel_mps2;
        ++n;
      }
    }
    if (n > 0) out.push_back({frame.camera_to_world->rotation(), sum / n});
  }
  return out;
}

// Angles between gravity through `accel_to_camera` and the world's down
// (world_up in motion-capture coordinates) seen from each frame's camera.
std::vector<double> disagreements_deg(const std::vector<Pairing>& pairs, const Eigen::Matrix3d& accel_to_camera,
                                      const Eigen::Vector3d& world_up) {
  std::vector<double> out;
  for (const Pairing& p : pairs) {
    const Eigen::Vector3d gravity_cam = travd::kinect::gravity_cam_from_accel(accel_to_camera, p.mean_accel_mps2);
    out.push_back(angle_deg(gravity_cam, -(p.camera_to_world.transpose() * world_up)));
  }
  return out;
}

}  // namespace

TEST_CASE("real Kinect v1 (TUM fr1_xyz): the default accelerometer axes give the motion-capture vertical",
          "[kinect][real]") {
  const std::string dir = TRAVD_TUM_FR1_XYZ_DIR;
  if (!std::filesystem::exists(dir + "/accelerometer_kinect.txt")) {
    WARN("skipped: the TUM fr1_xyz recording is not at " << dir);
    return;
  }
  const travd::TumSequence sequence = travd::TumSequence::open(dir);
  const std::vector<Pairing> pairs = pair_frames(sequence, read_kinect_accelerometer(dir + "/accelerometer_kinect.txt"));
  REQUIRE(pairs.size() > 700);  // 798 depth frames, nearly all with a pose

  const Eigen::Matrix3d mapping = travd::rotation_from_axes(travd::kinect::kAccelAxesInCamera, "default");
  const std::vector<double> raw = disagreements_deg(pairs, mapping, Eigen::Vector3d::UnitZ());
  INFO("against the motion-capture z: median " << quantile(raw, 0.5) << " deg, 95 % " << quantile(raw, 0.95));
  CHECK(quantile(raw, 0.5) <= 6.0);
  CHECK(quantile(raw, 0.95) <= 12.0);

  // The world's own vertical in motion-capture coordinates: the mean of the
  // measured up directions, rotated into the world.
  Eigen::Vector3d up_sum = Eigen::Vector3d::Zero();
  for (const Pairing& p : pairs) {
    up_sum -= (p.camera_to_world * travd::kinect::gravity_cam_from_accel(mapping, p.mean_accel_mps2)).normalized();
  }
  const Eigen::Vector3d world_up = up_sum.normalized();
  const double world_tilt_deg = angle_deg(world_up, Eigen::Vector3d::UnitZ());
  const std::vector<double> fitted = disagreements_deg(pairs, mapping, world_up);
  INFO("motion-capture z is " << world_tilt_deg << " deg from the fitted vertical; then median "
                              << quantile(fitted, 0.5) << " deg, 95 % " << quantile(fitted, 0.95));
  CHECK(world_tilt_deg < 6.0);  // "close to vertical"
  CHECK(quantile(fitted, 0.5) <= 4.0);
  CHECK(quantile(fitted, 0.95) <= 9.0);

  // Every other proper signed axis permutation agrees worse. All but one miss
  // by far; "x,-z,y" (the default turned 90 deg about the camera's x axis)
  // misses by less, because the camera looks about 45 deg down through much of
  // the recording, where that turn nearly maps the true gravity onto itself.
  const double default_median_deg = quantile(raw, 0.5);
  int far_off = 0;
  const std::array<const char*, 3> names{"x", "y", "z"};
  int others = 0;
  for (int px = 0; px < 3; ++px) {
    for (int py = 0; py < 3; ++py) {
      for (int pz = 0; pz < 3; ++pz) {
        if (px == py || py == pz || px == pz) continue;
        for (int signs = 0; signs < 8; ++signs) {
          const std::string axes = std::string((signs & 1) ? "-" : "") + names[static_cast<std::size_t>(px)] + "," +
                                   ((signs & 2) ? "-" : "") + names[static_cast<std::size_t>(py)] + "," +
                                   ((signs & 4) ? "-" : "") + names[static_cast<std::size_t>(pz)];
          Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
          r(px, 0) = (signs & 1) ? -1.0 : 1.0;
          r(py, 1) = (signs & 2) ? -1.0 : 1.0;
          r(pz, 2) = (signs & 4) ? -1.0 : 1.0;
          if (r.determinant() < 0.0 || r.isApprox(mapping)) continue;  // reflections are refused by the config
          ++others;
          INFO(axes);
          const double median_deg = quantile(disagreements_deg(pairs, r, Eigen::Vector3d::UnitZ()), 0.5);
          CHECK(median_deg > default_median_deg + 3.0);
          far_off += median_deg > 45.0 ? 1 : 0;
        }
      }
    }
  }
  CHECK(others == 23);
  CHECK(far_off >= 22);
}
