// travd-odom-send: sends robot-base odometry datagrams
// (include/travd/travd_odom.h) to travd's UDP odometry input, for bench tests
// and replays without a robot.
//
// Two modes:
// - constant: one pose (--x/--y/--z/--yaw-deg) re-sent at --rate-hz, each
//   datagram stamped with the time it is sent;
// - --groundtruth FILE: a TUM groundtruth.txt ("timestamp tx ty tz qx qy qz qw",
//   the CAMERA optical frame in a z-up world) turned into base poses: base
//   position = camera position (mount offset 0), base heading = heading of
//   the camera's horizontal forward (its z axis in the world). Paced in real
//   time; timestamps = CLOCK_MONOTONIC at start + (t - t0), so travd on the
//   same host sees measurements as they happen. Samples closer than
//   1 / --rate-hz to the previous one sent are skipped.
// Stamps use CLOCK_MONOTONIC (same host) unless --realtime (another host,
// clocks synchronised). Exits 0 after --count datagrams, the end of the file,
// or SIGINT/SIGTERM; 1 when the socket cannot be opened; 2 on a bad file.
#include <CLI/CLI.hpp>
#include <netdb.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "pose/camera_pose.hpp"
#include "pose/odometry_datagram.hpp"
#include "travd_version.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void sleep_until_monotonic_ns(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000);
  // Interrupted by a signal: the loop checks g_stop.
  (void)::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

// Returns a connected socket, or -errno (-EINVAL for a non-numeric address).
int open_sender(const std::string& host, std::uint16_t port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* resolved = nullptr;
  const std::string port_text = std::to_string(port);
  if (::getaddrinfo(host.c_str(), port_text.c_str(), &hints, &resolved) != 0 || resolved == nullptr) return -EINVAL;
  const int fd = ::socket(resolved->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    const int error = errno;
    ::freeaddrinfo(resolved);
    return -error;
  }
  const int connected = ::connect(fd, resolved->ai_addr, resolved->ai_addrlen);
  const int error = errno;
  ::freeaddrinfo(resolved);
  if (connected != 0) {
    ::close(fd);
    return -error;
  }
  return fd;
}

struct TimedBasePose {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

// TUM groundtruth.txt of the camera -> base poses (see the file comment).
std::vector<TimedBasePose> read_groundtruth(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw travd::InputError(path, "cannot open groundtruth file");
  std::vector<TimedBasePose> poses;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    double t = 0, tx = 0, ty = 0, tz = 0, qx = 0, qy = 0, qz = 0, qw = 0;
    std::string extra;
    if (!(fields >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw) || (fields >> extra)) {
      throw travd::InputError(path, line_number, "expected 'timestamp tx ty tz qx qy qz qw'");
    }
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (!std::isfinite(t) || !Eigen::Vector3d(tx, ty, tz).allFinite() || !q.coeffs().allFinite() ||
        std::abs(q.norm() - 1.0) > 1e-2) {
      throw travd::InputError(path, line_number, "non-finite value or quaternion not of unit length");
    }
    if (!poses.empty() && t <= poses.back().time_s) {
      throw travd::InputError(path, line_number, "timestamps must increase");
    }
    TimedBasePose pose;
    pose.time_s = t;
    pose.position_m = {tx, ty, tz};
    pose.yaw_rad = travd::pose::camera_heading_rad(q.normalized().toRotationMatrix());
    poses.push_back(pose);
  }
  if (poses.empty()) throw travd::InputError(path, "no poses in groundtruth file");
  return poses;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"travd-odom-send: send robot-base odometry datagrams (travd_odom.h) to travd"};
  app.set_version_flag("--version", std::string("travd-odom-send ") + TRAVD_VERSION_FULL);
  std::string host = "127.0.0.1";
  std::uint16_t port = TRAVD_ODOM_DEFAULT_PORT;
  double rate_hz = 50.0;
  std::string groundtruth;
  std::uint64_t count = 0;
  double x_m = 0.0, y_m = 0.0, z_m = 0.0, yaw_deg = 0.0;
  bool realtime = false;
  app.add_option("--host", host, "numeric IPv4/IPv6 address of travd")->capture_default_str();
  app.add_option("--port", port, "travd's odometry UDP port")->capture_default_str()->check(CLI::Range(1, 65535));
  app.add_option("--rate-hz", rate_hz, "send rate (constant pose) or maximum rate (groundtruth)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10000.0));
  app.add_option("--groundtruth", groundtruth, "TUM groundtruth.txt of the camera to replay as base poses")
      ->check(CLI::ExistingFile);
  app.add_option("--count", count, "stop after this many datagrams (0 = no limit)")->capture_default_str();
  app.add_option("--x", x_m, "constant pose: x, metres");
  app.add_option("--y", y_m, "constant pose: y, metres");
  app.add_option("--z", z_m, "constant pose: z, metres");
  app.add_option("--yaw-deg", yaw_deg, "constant pose: heading, degrees counter-clockwise from x");
  app.add_flag("--realtime", realtime, "stamp with CLOCK_REALTIME (sender on another host)");
  CLI11_PARSE(app, argc, argv);

  std::vector<TimedBasePose> poses;
  if (!groundtruth.empty()) {
    try {
      poses = read_groundtruth(groundtruth);
    } catch (const travd::InputError& e) {
      std::fprintf(stderr, "travd-odom-send: %s\n", e.what());
      return 2;
    }
  }
  const int fd = open_sender(host, port);
  if (fd < 0) {
    std::fprintf(stderr, "travd-odom-send: %s:%u: %s\n", host.c_str(), static_cast<unsigned>(port),
                 fd == -EINVAL ? "not a numeric IPv4/IPv6 address" : std::strerror(-fd));
    return 1;
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  const clockid_t stamp_clock = realtime ? CLOCK_REALTIME : CLOCK_MONOTONIC;
  const std::int64_t period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  std::uint64_t sent = 0, failed = 0;
  std::uint32_t sequence = 0;
  std::array<std::uint8_t, travd::pose::kOdometryDatagramBytes> bytes{};
  auto send_pose = [&](std::int64_t stamp_ns, const Eigen::Vector3d& position_m, double heading_rad) {
    travd::pose::OdometryMessage message;
    message.sequence = sequence++;
    message.flags = realtime ? TRAVD_ODOM_FLAG_REALTIME : 0u;
    message.timestamp_ns = static_cast<std::uint64_t>(stamp_ns);
    message.position_m = position_m;
    message.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(heading_rad, Eigen::Vector3d::UnitZ()));
    travd::pose::encode_odometry(message, bytes);
    if (::send(fd, bytes.data(), bytes.size(), 0) == static_cast<ssize_t>(bytes.size())) {
      ++sent;
    } else {
      ++failed;  // e.g. ECONNREFUSED while travd is not listening yet: keep going
    }
  };

  const std::int64_t start_monotonic_ns = now_ns(CLOCK_MONOTONIC);
  const std::int64_t start_stamp_ns = now_ns(stamp_clock);
  if (poses.empty()) {
    const Eigen::Vector3d position_m(x_m, y_m, z_m);
    for (std::int64_t k = 0; g_stop == 0 && (count == 0 || sent + failed < count); ++k) {
      sleep_until_monotonic_ns(start_monotonic_ns + k * period_ns);
      if (g_stop != 0) break;
      send_pose(now_ns(stamp_clock), position_m, travd::radians_from_degrees(yaw_deg));
    }
  } else {
    const double t0 = poses.front().time_s;
    double last_sent_s = -INFINITY;
    for (const TimedBasePose& pose : poses) {
      if (g_stop != 0 || (count != 0 && sent + failed >= count)) break;
      if (pose.time_s - last_sent_s < 1.0 / rate_hz - 1e-9) continue;
      last_sent_s = pose.time_s;
      const auto offset_ns = static_cast<std::int64_t>(std::llround((pose.time_s - t0) * 1e9));
      sleep_until_monotonic_ns(start_monotonic_ns + offset_ns);
      if (g_stop != 0) break;
      send_pose(start_stamp_ns + offset_ns, pose.position_m, pose.yaw_rad);
    }
  }
  std::printf("sent=%llu failed=%llu\n", static_cast<unsigned long long>(sent), static_cast<unsigned long long>(failed));
  ::close(fd);
  return 0;
}
