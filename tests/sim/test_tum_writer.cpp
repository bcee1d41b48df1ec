// The TUM writer's output parsed back: file lists, PNG values, poses.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/png.hpp"
#include "io/test_files.hpp"
#include "sim/trajectory.hpp"
#include "sim/tum_writer.hpp"

namespace {

// Data lines (not comments) of a text file, split into fields.
std::vector<std::vector<std::string>> data_lines(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::vector<std::vector<std::string>> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> row;
    std::string f;
    while (fields >> f) row.push_back(f);
    lines.push_back(row);
  }
  return lines;
}

}  // namespace

TEST_CASE("sim tum writer: lists, depth PNGs and poses read back", "[sim][writer]") {
  travd::test::TempDir dir;
  const travd::Intrinsics k = travd::Intrinsics::kinect_default(40, 30);
  travd::sim::TrajectoryConfig drive;
  drive.start_heading_deg = 30.0;
  drive.turn_rate_deg_s = 5.0;

  constexpr int kFrames = 3;
  std::vector<travd::CameraToMap> poses;
  {
    travd::sim::TumWriter writer(dir.path(), k, 5000.0, "unit test");
    travd::DepthImage depth;
    depth.resize(k.width_px, k.height_px);
    for (int f = 0; f < kFrames; ++f) {
      for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
        depth.depth_m[i] = 0.5f + 0.001f * static_cast<float>(i) + 0.1f * static_cast<float>(f);
      }
      depth.depth_m[0] = 0.0f;    // invalid stays 0
      depth.depth_m[1] = 20.0f;   // beyond 16 bits at 5000/m: invalid
      depth.depth_m[2] = -1.0f;   // nonsense: invalid
      const auto s = travd::sim::trajectory_at(drive, travd::sim::frame_elapsed_s(drive, f));
      poses.push_back(s.camera_to_world);
      writer.write_frame(f, s.timestamp_s, depth, s.camera_to_world, s.specific_force_cam_mps2);
    }
    writer.finish();
  }

  const auto depth_list = data_lines(dir.file("depth.txt"));
  REQUIRE(depth_list.size() == kFrames);
  CHECK(depth_list[1][1] == "depth/000001.png");
  CHECK(std::stod(depth_list[1][0]) == Approx(drive.start_time_s + 1.0 / 30.0).epsilon(1e-12));

  const travd::Gray16Image png = travd::read_png_gray16(dir.file(depth_list[2][1]));
  REQUIRE(png.width_px == 40);
  REQUIRE(png.height_px == 30);
  CHECK(png.pixels[0] == 0);
  CHECK(png.pixels[1] == 0);
  CHECK(png.pixels[2] == 0);
  for (const std::size_t i : {std::size_t{3}, std::size_t{500}, std::size_t{1199}}) {
    const double z = static_cast<double>(0.5f + 0.001f * static_cast<float>(i) + 0.2f);
    CHECK(png.pixels[i] == static_cast<std::uint16_t>(std::lround(z * 5000.0)));
  }

  const auto gt = data_lines(dir.file("groundtruth.txt"));
  REQUIRE(gt.size() == kFrames);
  REQUIRE(gt[0].size() == 8);
  CHECK(gt[0][0] == depth_list[0][0]);
  const Eigen::Vector3d t(std::stod(gt[0][1]), std::stod(gt[0][2]), std::stod(gt[0][3]));
  const Eigen::Quaterniond q(std::stod(gt[0][7]), std::stod(gt[0][4]), std::stod(gt[0][5]), std::stod(gt[0][6]));
  CHECK(q.w() >= 0.0);
  CHECK((t - poses[0].translation()).norm() < 1e-6);
  CHECK((q.toRotationMatrix() - poses[0].linear()).norm() < 1e-6);

  const auto accel = data_lines(dir.file("accelerometer.txt"));
  REQUIRE(accel.size() == kFrames);
  const Eigen::Vector3d a(std::stod(accel[0][1]), std::stod(accel[0][2]), std::stod(accel[0][3]));
  CHECK(a.norm() == Approx(9.81).epsilon(1e-3));
  CHECK((poses[0].linear() * a).z() == Approx(9.81).epsilon(1e-3));  // points up in the world

  const auto calibration = data_lines(dir.file("calibration.txt"));
  REQUIRE(calibration.size() == 1);
  REQUIRE(calibration[0].size() == 5);
  CHECK(std::stod(calibration[0][0]) == Approx(k.fx_px));
  CHECK(std::stod(calibration[0][3]) == Approx(k.cy_px));
  CHECK(std::stod(calibration[0][4]) == Approx(5000.0));
}

TEST_CASE("sim tum writer: an unwritable directory names the path", "[sim][writer]") {
  travd::test::TempDir dir;
  const std::string blocker = dir.write("file", "not a directory");
  CHECK_THROWS_WITH(travd::sim::TumWriter(std::filesystem::path(blocker) / "seq",
                                          travd::Intrinsics::kinect_default(40, 30), 5000.0, "x"),
                    Catch::Contains(blocker));
}
