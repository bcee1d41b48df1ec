// canimu_send: plays an Xsens MTi-600 on a CAN interface, for bench tests of
// travd's IMU path without the sensor (vcan0 or a real bus).
//
// Each sample is sent as the MTi groups it: SampleTime, StatusWord
// (FilterValid set), Quaternion, Acceleration, at --rate-hz, for an IMU
// tilted by --roll-deg/--pitch-deg/--yaw-deg and optionally rocking
// sinusoidally in roll (--sway-deg at --sway-hz), with uniform accelerometer
// noise. Exits 1 with the reason when the interface cannot be opened.
#include <CLI/CLI.hpp>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <numbers>
#include <random>

#include "acquire/xsens_can.hpp"
#include "core/angles.hpp"
#include "travd_version.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double rad(double deg) { return travd::radians_from_degrees(deg); }

int open_sender(const std::string& interface_name) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return -errno;
  ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0);  // send only
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(::if_nametoindex(interface_name.c_str()));
  if (address.can_ifindex == 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    const int error_number = errno;
    ::close(fd);
    return -error_number;
  }
  return fd;
}

// Returns false on a write error other than a full queue (which is retried
// by dropping the frame, as a real sensor would).
bool send(int fd, const travd::CanFrame& frame, std::uint64_t& dropped) {
  can_frame raw{};
  raw.can_id = frame.id;
  raw.len = frame.length_bytes;
  std::memcpy(raw.data, frame.data.data(), frame.length_bytes);
  if (::write(fd, &raw, sizeof(raw)) == static_cast<ssize_t>(sizeof(raw))) return true;
  if (errno == ENOBUFS || errno == EAGAIN) {
    ++dropped;
    return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"canimu_send: send Xsens MTi-600 CAN frames (SampleTime, StatusWord, Quaternion, Acceleration)"};
  app.set_version_flag("--version", std::string("canimu_send ") + TRAVD_VERSION_FULL);
  std::string interface_name = "vcan0";
  double rate_hz = 100.0;
  double duration_s = 10.0;
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double yaw_deg = 0.0;
  double sway_deg = 0.0;
  double sway_hz = 0.5;
  double noise_mps2 = 0.05;
  bool acceleration_only = false;
  app.add_option("-i,--interface", interface_name, "CAN interface")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "samples per second")->capture_default_str()->check(CLI::Range(1.0, 2000.0));
  app.add_option("--duration-s", duration_s, "0 = until interrupted")->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--roll-deg", roll_deg, "tilt about IMU x")->capture_default_str();
  app.add_option("--pitch-deg", pitch_deg, "tilt about IMU y")->capture_default_str();
  app.add_option("--yaw-deg", yaw_deg, "heading about world z")->capture_default_str();
  app.add_option("--sway-deg", sway_deg, "roll rocking amplitude")->capture_default_str();
  app.add_option("--sway-hz", sway_hz, "roll rocking frequency")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--noise-mps2", noise_mps2, "uniform accelerometer noise half-width")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--acceleration-only", acceleration_only, "send no quaternions (tests the low-pass fallback)");
  CLI11_PARSE(app, argc, argv);

  const int fd = open_sender(interface_name);
  if (fd < 0) {
    std::fprintf(stderr, "canimu_send: CAN interface '%s': %s (errno %d)\n", interface_name.c_str(),
                 std::strerror(-fd), -fd);
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const travd::XsensCanConfig config;
  std::mt19937 random(12345);
  std::uniform_real_distribution<double> noise(-noise_mps2, noise_mps2);
  const double period_s = 1.0 / rate_hz;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::uint64_t samples = 0;
  std::uint64_t dropped = 0;
  constexpr double kG = 9.81;
  for (; g_stop == 0; ++samples) {
    const double t_s = static_cast<double>(samples) * period_s;
    if (duration_s > 0.0 && t_s >= duration_s) break;
    const double roll_now_deg = roll_deg + sway_deg * std::sin(2.0 * std::numbers::pi * sway_hz * t_s);
    const Eigen::Quaterniond imu_to_world = Eigen::AngleAxisd(rad(yaw_deg), Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(rad(pitch_deg), Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(rad(roll_now_deg), Eigen::Vector3d::UnitX());
    // At rest the accelerometer measures the reaction to gravity: +g along world up.
    const Eigen::Vector3d specific_force =
        imu_to_world.conjugate() * Eigen::Vector3d(0, 0, kG) + Eigen::Vector3d(noise(random), noise(random), noise(random));
    const auto sample_time_us = static_cast<std::uint32_t>(std::llround(t_s * 1e6) & 0xFFFFFFFFll);

    bool ok = send(fd, travd::encode_xsens_sample_time(config, sample_time_us), dropped);
    ok = ok && send(fd, travd::encode_xsens_status_word(config, 0x2u), dropped);
    if (!acceleration_only) ok = ok && send(fd, travd::encode_xsens_quaternion(config, imu_to_world), dropped);
    ok = ok && send(fd, travd::encode_xsens_acceleration(config, specific_force), dropped);
    if (!ok) {
      std::fprintf(stderr, "canimu_send: write on '%s' failed: %s (errno %d)\n", interface_name.c_str(),
                   std::strerror(errno), errno);
      ::close(fd);
      return 1;
    }

    const auto period_ns = static_cast<long>(period_s * 1e9);
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  std::printf("canimu_send: %llu samples on %s, %llu frames dropped (queue full)\n",
              static_cast<unsigned long long>(samples), interface_name.c_str(),
              static_cast<unsigned long long>(dropped));
  ::close(fd);
  return 0;
}
