#include "sim/tum_writer.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <system_error>

#include "core/error.hpp"
#include "eval/tum_trajectory.hpp"
#include "io/png.hpp"

namespace travd::sim {

std::string depth_file_name(int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "depth/%06d.png", frame);
  return name;
}

TumWriter::TumWriter(const std::filesystem::path& out_dir, const Intrinsics& intrinsics, double depth_units_per_m,
                     const std::string& description)
    : out_dir_(out_dir), intrinsics_(intrinsics), depth_units_per_m_(depth_units_per_m) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir_ / "depth", ec);
  if (ec) throw InputError((out_dir_ / "depth").string(), "cannot create directory: " + ec.message());

  File calibration = open("calibration.txt");
  std::fprintf(calibration.get(), "# fx fy cx cy depth_scale\n%.6f %.6f %.6f %.6f %.6g\n", intrinsics.fx_px,
               intrinsics.fy_px, intrinsics.cx_px, intrinsics.cy_px, depth_units_per_m);
  check(calibration, "calibration.txt");

  depth_list_ = open("depth.txt");
  std::fprintf(depth_list_.get(), "# depth maps (simulated)\n# %s\n# timestamp filename\n", description.c_str());
  groundtruth_ = open("groundtruth.txt");
  std::fprintf(groundtruth_.get(),
               "# ground truth trajectory: camera optical frame (x right, y down, z forward)"
               " in the world (z up)\n"
               "# %s\n# timestamp tx ty tz qx qy qz qw\n",
               description.c_str());
  accelerometer_ = open("accelerometer.txt");
  std::fprintf(accelerometer_.get(),
               "# accelerometer data: specific force in the camera optical frame, m/s^2"
               " (reads +g up at rest)\n"
               "# %s\n# timestamp ax ay az\n",
               description.c_str());
  pixels_.resize(static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px));
}

TumWriter::~TumWriter() {
  try {
    finish();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

TumWriter::File TumWriter::open(const std::string& name) {
  const std::string path = (out_dir_ / name).string();
  File f(std::fopen(path.c_str(), "w"));
  if (!f) throw InputError(path, std::string("cannot open for writing: ") + std::strerror(errno));
  return f;
}

void TumWriter::check(const File& file, const std::string& name) {
  if (file && (std::fflush(file.get()) != 0 || std::ferror(file.get()))) {
    throw InputError((out_dir_ / name).string(), "write failed");
  }
}

void TumWriter::write_frame(int frame, double timestamp_s, const DepthImage& depth,
                            const CameraToMap& camera_to_world, const Eigen::Vector3d& specific_force_cam_mps2) {
  if (!depth_list_) throw InputError(out_dir_.string(), "write_frame() after finish()");
  if (depth.width_px != intrinsics_.width_px || depth.height_px != intrinsics_.height_px) {
    throw InputError(out_dir_.string(), "frame " + std::to_string(frame) + ": depth image size does not match");
  }
  for (std::size_t i = 0; i < pixels_.size(); ++i) {
    const double units = std::nearbyint(static_cast<double>(depth.depth_m[i]) * depth_units_per_m_);
    pixels_[i] = (units > 0.0 && units <= 65535.0) ? static_cast<std::uint16_t>(units) : std::uint16_t{0};
  }
  const std::string name = depth_file_name(frame);
  write_png_gray16((out_dir_ / name).string(), depth.width_px, depth.height_px, pixels_.data());

  std::fprintf(depth_list_.get(), "%.6f %s\n", timestamp_s, name.c_str());
  std::fprintf(groundtruth_.get(), "%s\n", format_tum_pose(timestamp_s, camera_to_world).c_str());
  std::fprintf(accelerometer_.get(), "%.6f %.6f %.6f %.6f\n", timestamp_s, specific_force_cam_mps2.x(),
               specific_force_cam_mps2.y(), specific_force_cam_mps2.z());
}

void TumWriter::write_odometry(double timestamp_s, const CameraToMap& camera_to_odometry,
                               const std::string& description) {
  if (!depth_list_) throw InputError(out_dir_.string(), "write_odometry() after finish()");
  if (!odometry_) {
    odometry_ = open("odometry.txt");
    std::fprintf(odometry_.get(),
                 "# wheel-odometry-like camera trajectory (simulated): camera optical frame in the odometry frame\n"
                 "# %s\n# timestamp tx ty tz qx qy qz qw\n",
                 description.c_str());
  }
  std::fprintf(odometry_.get(), "%s\n", format_tum_pose(timestamp_s, camera_to_odometry).c_str());
}

void TumWriter::finish() {
  check(depth_list_, "depth.txt");
  check(groundtruth_, "groundtruth.txt");
  check(accelerometer_, "accelerometer.txt");
  check(odometry_, "odometry.txt");
  odometry_.reset();
  depth_list_.reset();
  groundtruth_.reset();
  accelerometer_.reset();
}

}  // namespace travd::sim
