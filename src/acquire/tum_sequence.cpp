#include "acquire/tum_sequence.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "core/error.hpp"

namespace travd {
namespace {

namespace fs = std::filesystem;

constexpr double kQuaternionNormTolerance = 1e-2;

// One data line of a TUM text file, split at whitespace.
struct DataLine {
  int number = 0;
  std::vector<std::string_view> fields;
};

class TextFile {
 public:
  // Reads path; comment ('#' first) and blank lines are dropped.
  explicit TextFile(std::string path) : path_(std::move(path)) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) throw InputError(path_, std::string("cannot open: ") + std::strerror(errno));
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      raw_lines_.push_back(line);
      line_numbers_.push_back(number);
    }
    if (in.bad()) throw InputError(path_, "read error");
    for (std::size_t i = 0; i < raw_lines_.size(); ++i) {
      const std::string_view text = raw_lines_[i];
      DataLine data;
      data.number = line_numbers_[i];
      std::size_t pos = 0;
      while (pos < text.size()) {
        const auto start = text.find_first_not_of(" \t\r", pos);
        if (start == std::string_view::npos) break;
        const auto end = std::min(text.find_first_of(" \t\r", start), text.size());
        data.fields.push_back(text.substr(start, end - start));
        pos = end;
      }
      if (data.fields.empty() || data.fields.front().front() == '#') continue;
      lines_.push_back(std::move(data));
    }
  }
  TextFile(const TextFile&) = delete;  // lines_ views into raw_lines_
  TextFile& operator=(const TextFile&) = delete;

  [[nodiscard]] const std::vector<DataLine>& lines() const { return lines_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  [[noreturn]] void fail(const DataLine& line, const std::string& message) const {
    throw InputError(path_, line.number, message);
  }

  void expect_fields(const DataLine& line, std::size_t count, const char* layout) const {
    if (line.fields.size() != count) {
      fail(line, "expected " + std::to_string(count) + " fields '" + layout + "', got " +
                     std::to_string(line.fields.size()));
    }
  }

  [[nodiscard]] double number(const DataLine& line, std::size_t field, const char* name) const {
    const std::string_view text = line.fields[field];
    double value = 0.0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size()) {
      fail(line, std::string(name) + ": not a number: '" + std::string(text) + "'");
    }
    if (!std::isfinite(value)) fail(line, std::string(name) + ": not finite: '" + std::string(text) + "'");
    return value;
  }

  // Timestamps of each file must grow strictly: matching relies on the order.
  double timestamp(const DataLine& line, double& previous) const {
    const double t = number(line, 0, "timestamp");
    if (t <= previous) {
      fail(line, "timestamp " + std::string(line.fields[0]) + " does not increase (previous line had " +
                     std::to_string(previous) + ")");
    }
    previous = t;
    return t;
  }

 private:
  std::string path_;
  std::vector<std::string> raw_lines_;
  std::vector<int> line_numbers_;
  std::vector<DataLine> lines_;
};

template <typename Sample>
struct TimedSamples {
  std::vector<double> timestamps_s;
  std::vector<Sample> samples;

  // Index of the sample nearest to t, if within max_dt.
  [[nodiscard]] std::optional<std::size_t> nearest(double t, double max_dt) const {
    if (timestamps_s.empty()) return std::nullopt;
    const auto it = std::lower_bound(timestamps_s.begin(), timestamps_s.end(), t);
    std::size_t best = static_cast<std::size_t>(it - timestamps_s.begin());
    if (best == timestamps_s.size() || (best > 0 && t - timestamps_s[best - 1] <= timestamps_s[best] - t)) {
      --best;
    }
    if (std::abs(timestamps_s[best] - t) > max_dt) return std::nullopt;
    return best;
  }
};

TimedSamples<CameraToMap> read_groundtruth(const std::string& path) {
  const TextFile file(path);
  TimedSamples<CameraToMap> poses;
  double previous = -std::numeric_limits<double>::infinity();
  for (const DataLine& line : file.lines()) {
    file.expect_fields(line, 8, "timestamp tx ty tz qx qy qz qw");
    const double t = file.timestamp(line, previous);
    const Eigen::Vector3d translation(file.number(line, 1, "tx"), file.number(line, 2, "ty"),
                                      file.number(line, 3, "tz"));
    Eigen::Quaterniond q(file.number(line, 7, "qw"), file.number(line, 4, "qx"), file.number(line, 5, "qy"),
                         file.number(line, 6, "qz"));
    const double norm = q.norm();
    if (norm == 0.0) file.fail(line, "zero quaternion");
    if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
      file.fail(line, "quaternion norm " + std::to_string(norm) + " is not 1 (tolerance " +
                          std::to_string(kQuaternionNormTolerance) + ")");
    }
    q.normalize();
    CameraToMap pose = CameraToMap::Identity();
    pose.linear() = q.toRotationMatrix();
    pose.translation() = translation;
    poses.timestamps_s.push_back(t);
    poses.samples.push_back(pose);
  }
  return poses;
}

TimedSamples<Eigen::Vector3d> read_accelerometer(const std::string& path) {
  const TextFile file(path);
  TimedSamples<Eigen::Vector3d> gravity;
  double previous = -std::numeric_limits<double>::infinity();
  for (const DataLine& line : file.lines()) {
    file.expect_fields(line, 4, "timestamp ax ay az");
    const double t = file.timestamp(line, previous);
    const Eigen::Vector3d specific_force(file.number(line, 1, "ax"), file.number(line, 2, "ay"),
                                         file.number(line, 3, "az"));
    gravity.timestamps_s.push_back(t);
    gravity.samples.push_back(-specific_force);
  }
  return gravity;
}

struct Calibration {
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  std::optional<double> depth_units_per_m;
  int line = 0;
};

Calibration read_calibration(const std::string& path) {
  const TextFile file(path);
  if (file.lines().empty()) throw InputError(path, "no data line (expected 'fx fy cx cy [depth_scale]')");
  if (file.lines().size() > 1) file.fail(file.lines()[1], "more than one data line");
  const DataLine& line = file.lines().front();
  if (line.fields.size() != 4 && line.fields.size() != 5) {
    file.fail(line, "expected 4 or 5 fields 'fx fy cx cy [depth_scale]', got " + std::to_string(line.fields.size()));
  }
  Calibration calibration;
  calibration.line = line.number;
  calibration.fx_px = file.number(line, 0, "fx");
  calibration.fy_px = file.number(line, 1, "fy");
  calibration.cx_px = file.number(line, 2, "cx");
  calibration.cy_px = file.number(line, 3, "cy");
  if (calibration.fx_px <= 0.0 || calibration.fy_px <= 0.0) file.fail(line, "focal lengths must be > 0");
  if (line.fields.size() == 5) {
    calibration.depth_units_per_m = file.number(line, 4, "depth_scale");
    if (*calibration.depth_units_per_m <= 0.0) file.fail(line, "depth_scale must be > 0");
  }
  return calibration;
}

}  // namespace

TumSequence TumSequence::open(const std::string& dir, double max_time_difference_s) {
  if (!std::isfinite(max_time_difference_s) || max_time_difference_s < 0.0) {
    throw std::invalid_argument("TumSequence::open: max_time_difference_s must be finite and >= 0");
  }
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "not a directory (expected a TUM RGB-D sequence)");
  const fs::path root(dir);

  TumSequence sequence;
  sequence.directory_ = dir;

  const std::string depth_list = (root / "depth.txt").string();
  if (!fs::exists(depth_list, ec)) throw InputError(depth_list, "missing (a TUM sequence needs depth.txt)");
  {
    const TextFile file(depth_list);
    double previous = -std::numeric_limits<double>::infinity();
    for (const DataLine& line : file.lines()) {
      file.expect_fields(line, 2, "timestamp path");
      TumFrame frame;
      frame.timestamp_s = file.timestamp(line, previous);
      const fs::path image(line.fields[1]);
      frame.depth_path = image.is_absolute() ? image.string() : (root / image).string();
      frame.depth_txt_line = line.number;
      sequence.frames_.push_back(std::move(frame));
    }
    if (sequence.frames_.empty()) throw InputError(depth_list, "lists no depth images");
  }

  const std::string groundtruth = (root / "groundtruth.txt").string();
  if (fs::exists(groundtruth, ec)) {
    sequence.has_poses_ = true;
    const auto poses = read_groundtruth(groundtruth);
    for (TumFrame& frame : sequence.frames_) {
      if (const auto i = poses.nearest(frame.timestamp_s, max_time_difference_s)) {
        frame.camera_to_world = poses.samples[*i];
      }
    }
  }

  const std::string accelerometer = (root / "accelerometer.txt").string();
  if (fs::exists(accelerometer, ec)) {
    sequence.has_accelerometer_ = true;
    const auto gravity = read_accelerometer(accelerometer);
    for (TumFrame& frame : sequence.frames_) {
      if (const auto i = gravity.nearest(frame.timestamp_s, max_time_difference_s)) {
        frame.gravity_cam = gravity.samples[*i];
      }
    }
  }

  // The first image fixes the sequence's resolution (and the default intrinsics).
  const Gray16Image first = read_png_gray16(sequence.frames_.front().depth_path);
  sequence.intrinsics_ = Intrinsics::kinect_default(first.width_px, first.height_px);

  const std::string calibration_path = (root / "calibration.txt").string();
  if (fs::exists(calibration_path, ec)) {
    const Calibration calibration = read_calibration(calibration_path);
    if (calibration.cx_px < 0.0 || calibration.cx_px > first.width_px - 1 || calibration.cy_px < 0.0 ||
        calibration.cy_px > first.height_px - 1) {
      throw InputError(calibration_path, calibration.line,
                       "principal point lies outside the " + std::to_string(first.width_px) + "x" +
                           std::to_string(first.height_px) + " depth image");
    }
    sequence.intrinsics_.fx_px = calibration.fx_px;
    sequence.intrinsics_.fy_px = calibration.fy_px;
    sequence.intrinsics_.cx_px = calibration.cx_px;
    sequence.intrinsics_.cy_px = calibration.cy_px;
    if (calibration.depth_units_per_m) sequence.depth_units_per_m_ = *calibration.depth_units_per_m;
  }
  return sequence;
}

void TumSequence::load_depth(std::size_t i, DepthImage& out, Gray16Image& scratch) const {
  const TumFrame& f = frame(i);
  read_png_gray16(f.depth_path, scratch);
  if (scratch.width_px != intrinsics_.width_px || scratch.height_px != intrinsics_.height_px) {
    throw InputError(f.depth_path, "size " + std::to_string(scratch.width_px) + "x" +
                                       std::to_string(scratch.height_px) + " differs from the sequence's " +
                                       std::to_string(intrinsics_.width_px) + "x" +
                                       std::to_string(intrinsics_.height_px));
  }
  depth_from_gray16(scratch, depth_units_per_m_, out);
}

void depth_from_gray16(const Gray16Image& raw, double units_per_m, DepthImage& out) {
  if (!(units_per_m > 0.0) || !std::isfinite(units_per_m)) {
    throw std::invalid_argument("depth_from_gray16: units_per_m must be finite and > 0");
  }
  if (out.width_px != raw.width_px || out.height_px != raw.height_px || out.depth_m.size() != raw.pixels.size()) {
    out.resize(raw.width_px, raw.height_px);
  }
  const double metres_per_unit = 1.0 / units_per_m;
  for (std::size_t i = 0; i < raw.pixels.size(); ++i) {
    // 0 means "no return" and must stay exactly 0.
    out.depth_m[i] = static_cast<float>(static_cast<double>(raw.pixels[i]) * metres_per_unit);
  }
}

}  // namespace travd
