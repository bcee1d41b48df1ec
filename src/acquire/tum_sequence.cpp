#include "acquire/tum_sequence.hpp"

#include <algorithm>
#include <array>
#include <limits>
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

// One data line of a TUM text file, split at whitespace. Views into the
// reader's line buffer: valid until its next next().
struct DataLine {
  static constexpr std::size_t kMaxFields = 9;  // groundtruth has 8
  int number = 0;
  std::size_t field_count = 0;  // may exceed kMaxFields: only the count is kept then
  std::array<std::string_view, kMaxFields> fields{};
};

// Reads a text file a line at a time (never whole: a recording's depth.txt
// can have millions of lines); comment ('#' first) and blank lines skipped.
class LineReader {
 public:
  explicit LineReader(std::string path) : path_(std::move(path)), in_(path_, std::ios::binary) {
    if (!in_) throw InputError(path_, std::string("cannot open: ") + std::strerror(errno));
  }

  // The next data line, false at the end.
  bool next(DataLine& data) {
    while (std::getline(in_, text_)) {
      data.number = ++number_;
      data.field_count = 0;
      const std::string_view text = text_;
      std::size_t pos = 0;
      while (pos < text.size()) {
        const auto start = text.find_first_not_of(" \t\r", pos);
        if (start == std::string_view::npos) break;
        const auto end = std::min(text.find_first_of(" \t\r", start), text.size());
        if (data.field_count < DataLine::kMaxFields) data.fields[data.field_count] = text.substr(start, end - start);
        ++data.field_count;
        pos = end;
      }
      if (data.field_count == 0 || data.fields[0].front() == '#') continue;
      return true;
    }
    if (in_.bad()) throw InputError(path_, "read error");
    return false;
  }

  [[nodiscard]] const std::string& path() const { return path_; }

  [[noreturn]] void fail(const DataLine& line, const std::string& message) const {
    throw InputError(path_, line.number, message);
  }

  void expect_fields(const DataLine& line, std::size_t count, const char* layout) const {
    if (line.field_count != count) {
      fail(line, "expected " + std::to_string(count) + " fields '" + layout + "', got " +
                     std::to_string(line.field_count));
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
  std::ifstream in_;
  std::string text_;
  int number_ = 0;
};

// Matches a timestamped file's samples to the frames' increasing timestamps,
// reading the file once alongside them: the sample nearest to each frame (the
// earlier one on a tie), if within max_dt. Keeps two samples, not the file.
template <typename Sample, typename Parse>
class NearestSampleStream {
 public:
  NearestSampleStream(const std::string& path, Parse parse) : reader_(path), parse_(std::move(parse)) { advance(); }

  std::optional<Sample> nearest(double t, double max_dt) {
    while (after_ && after_->first < t) {
      before_ = after_;
      advance();
    }
    const std::optional<std::pair<double, Sample>>* best = &after_;
    if (!after_ || (before_ && t - before_->first <= after_->first - t)) best = &before_;
    if (!*best || std::abs((*best)->first - t) > max_dt) return std::nullopt;
    return (*best)->second;
  }

  // Reads what is left, so that a defect anywhere in the file is reported.
  void finish() {
    while (after_) advance();
  }

 private:
  void advance() {
    DataLine line;
    if (!reader_.next(line)) {
      after_.reset();
      return;
    }
    const double t = reader_.timestamp(line, previous_);
    after_.emplace(t, parse_(reader_, line));
  }

  LineReader reader_;
  Parse parse_;
  double previous_ = -std::numeric_limits<double>::infinity();
  std::optional<std::pair<double, Sample>> before_, after_;
};

std::pair<Eigen::Quaterniond, Eigen::Vector3d> parse_pose(const LineReader& file, const DataLine& line) {
  file.expect_fields(line, 8, "timestamp tx ty tz qx qy qz qw");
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
  return {q, translation};
}

Eigen::Vector3d parse_gravity(const LineReader& file, const DataLine& line) {
  file.expect_fields(line, 4, "timestamp ax ay az");
  const Eigen::Vector3d specific_force(file.number(line, 1, "ax"), file.number(line, 2, "ay"),
                                       file.number(line, 3, "az"));
  return -specific_force;
}

struct Calibration {
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  std::optional<double> depth_units_per_m;
  int line = 0;
};

Calibration read_calibration(const std::string& path) {
  LineReader file(path);
  DataLine line;
  if (!file.next(line)) throw InputError(path, "no data line (expected 'fx fy cx cy [depth_scale]')");
  // The views point into the reader's buffer, which the look for a second
  // line reuses: keep the first line's fields.
  std::array<std::string, DataLine::kMaxFields> kept;
  for (std::size_t i = 0; i < std::min(line.field_count, DataLine::kMaxFields); ++i) {
    kept[i] = std::string(line.fields[i]);
    line.fields[i] = kept[i];
  }
  DataLine extra;
  if (file.next(extra)) file.fail(extra, "more than one data line");
  if (line.field_count != 4 && line.field_count != 5) {
    file.fail(line, "expected 4 or 5 fields 'fx fy cx cy [depth_scale]', got " + std::to_string(line.field_count));
  }
  Calibration calibration;
  calibration.line = line.number;
  calibration.fx_px = file.number(line, 0, "fx");
  calibration.fy_px = file.number(line, 1, "fy");
  calibration.cx_px = file.number(line, 2, "cx");
  calibration.cy_px = file.number(line, 3, "cy");
  if (calibration.fx_px <= 0.0 || calibration.fy_px <= 0.0) file.fail(line, "focal lengths must be > 0");
  if (line.field_count == 5) {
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
    LineReader file(depth_list);
    double previous = -std::numeric_limits<double>::infinity();
    for (DataLine line; file.next(line);) {
      file.expect_fields(line, 2, "timestamp path");
      FrameRecord frame{};
      frame.timestamp_s = file.timestamp(line, previous);
      if (sequence.paths_.size() + line.fields[1].size() > std::numeric_limits<std::uint32_t>::max()) {
        file.fail(line, "depth.txt's paths exceed 4 GiB");
      }
      frame.path_begin = static_cast<std::uint32_t>(sequence.paths_.size());
      frame.depth_txt_line = line.number;
      sequence.paths_.append(line.fields[1]);
      sequence.frames_.push_back(frame);
    }
    if (sequence.frames_.empty()) throw InputError(depth_list, "lists no depth images");
    sequence.frames_.shrink_to_fit();
    sequence.paths_.shrink_to_fit();
  }

  const std::string groundtruth = (root / "groundtruth.txt").string();
  if (fs::exists(groundtruth, ec)) {
    sequence.has_poses_ = true;
    NearestSampleStream<std::pair<Eigen::Quaterniond, Eigen::Vector3d>, decltype(&parse_pose)> poses(groundtruth,
                                                                                                       &parse_pose);
    for (FrameRecord& frame : sequence.frames_) {
      if (const auto pose = poses.nearest(frame.timestamp_s, max_time_difference_s)) {
        frame.pose = static_cast<std::int32_t>(sequence.poses_.size());
        sequence.poses_.push_back(PoseRecord{pose->first, pose->second});
      }
    }
    poses.finish();
    sequence.poses_.shrink_to_fit();
  }

  const std::string accelerometer = (root / "accelerometer.txt").string();
  if (fs::exists(accelerometer, ec)) {
    sequence.has_accelerometer_ = true;
    NearestSampleStream<Eigen::Vector3d, decltype(&parse_gravity)> gravity(accelerometer, &parse_gravity);
    for (FrameRecord& frame : sequence.frames_) {
      if (const auto g = gravity.nearest(frame.timestamp_s, max_time_difference_s)) {
        frame.gravity = static_cast<std::int32_t>(sequence.gravity_.size());
        sequence.gravity_.push_back(*g);
      }
    }
    gravity.finish();
    sequence.gravity_.shrink_to_fit();
  }

  // The first image fixes the sequence's resolution (and the default intrinsics).
  const Gray16Image first = read_png_gray16(sequence.depth_path(0));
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

const TumSequence::FrameRecord& TumSequence::record(std::size_t i) const {
  if (i >= frames_.size()) {
    throw std::out_of_range("TumSequence: frame " + std::to_string(i) + " of " + std::to_string(frames_.size()));
  }
  return frames_[i];
}

TumFrame TumSequence::frame(std::size_t i) const {
  const FrameRecord& r = record(i);
  TumFrame f;
  f.timestamp_s = r.timestamp_s;
  f.depth_txt_line = r.depth_txt_line;
  if (r.pose >= 0) {
    const PoseRecord& p = poses_[static_cast<std::size_t>(r.pose)];
    CameraToMap pose = CameraToMap::Identity();
    pose.linear() = p.rotation.toRotationMatrix();
    pose.translation() = p.translation;
    f.camera_to_world = pose;
  }
  if (r.gravity >= 0) f.gravity_cam = gravity_[static_cast<std::size_t>(r.gravity)];
  return f;
}

void TumSequence::depth_path(std::size_t i, std::string& out) const {
  const FrameRecord& r = record(i);
  const std::size_t end = i + 1 < frames_.size() ? frames_[i + 1].path_begin : paths_.size();
  const std::string_view written = std::string_view(paths_).substr(r.path_begin, end - r.path_begin);
  out.clear();
  if (written.front() != '/') {
    out.append(directory_);
    if (!directory_.empty() && directory_.back() != '/') out.push_back('/');
  }
  out.append(written);
}

std::string TumSequence::depth_path(std::size_t i) const {
  std::string out;
  depth_path(i, out);
  return out;
}

void TumSequence::load_depth(std::size_t i, DepthImage& out, LoadScratch& scratch) const {
  depth_path(i, scratch.path);
  read_png_gray16(scratch.path, scratch.image);
  if (scratch.image.width_px != intrinsics_.width_px || scratch.image.height_px != intrinsics_.height_px) {
    throw InputError(scratch.path, "size " + std::to_string(scratch.image.width_px) + "x" +
                                       std::to_string(scratch.image.height_px) + " differs from the sequence's " +
                                       std::to_string(intrinsics_.width_px) + "x" +
                                       std::to_string(intrinsics_.height_px));
  }
  depth_from_gray16(scratch.image, depth_units_per_m_, out);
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
