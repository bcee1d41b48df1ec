#include "eval/tum_trajectory.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.hpp"

namespace travd {
namespace {

constexpr double kQuaternionNormTolerance = 1e-2;

double parse_number(const std::string& path, int line, const std::string& text, const char* name) {
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size() || !std::isfinite(value)) {
    throw InputError(path, line, std::string(name) + ": not a finite number: '" + text + "'");
  }
  return value;
}

}  // namespace

std::string format_tum_pose(double timestamp_s, const Eigen::Isometry3d& pose) {
  Eigen::Quaterniond q(pose.linear());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one of the two equal quaternions, always the same
  const Eigen::Vector3d& t = pose.translation();
  char line[192];
  std::snprintf(line, sizeof line, "%.6f %.7f %.7f %.7f %.9f %.9f %.9f %.9f", timestamp_s, t.x(), t.y(), t.z(),
                q.x(), q.y(), q.z(), q.w());
  return line;
}

Trajectory read_tum_trajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  static const char* const kNames[] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  Trajectory trajectory;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream fields(text);
    std::vector<std::string> f;
    for (std::string field; fields >> field;) f.push_back(field);
    if (f.empty() || f.front().front() == '#') continue;
    if (f.size() != 8) {
      throw InputError(path, line,
                       "expected 8 fields 'timestamp tx ty tz qx qy qz qw', got " + std::to_string(f.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = parse_number(path, line, f[static_cast<std::size_t>(i)], kNames[i]);
    if (!trajectory.empty() && !(v[0] > trajectory.back().timestamp_s)) {
      throw InputError(path, line, "timestamp " + f[0] + " does not increase");
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > kQuaternionNormTolerance) {
      throw InputError(path, line, "quaternion norm " + std::to_string(q.norm()) + " is not 1");
    }
    StampedPose pose;
    pose.timestamp_s = v[0];
    pose.pose.linear() = q.normalized().toRotationMatrix();
    pose.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    trajectory.push_back(pose);
  }
  if (in.bad()) throw InputError(path, "read error");
  return trajectory;
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory, const std::string& header_comment) {
  std::ofstream out(path);
  if (!out) throw InputError(path, std::string("cannot create: ") + std::strerror(errno));
  std::istringstream header(header_comment);
  for (std::string line; std::getline(header, line);) out << "# " << line << '\n';
  for (const StampedPose& p : trajectory) out << format_tum_pose(p.timestamp_s, p.pose) << '\n';
  out.flush();
  if (!out) throw InputError(path, "write error");
}

}  // namespace travd
