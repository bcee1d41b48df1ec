// In-VM test of travd's CAN IMU reader against a real Linux CAN stack (vcan).
//
// Runs as PID 1's child inside the initramfs that run_vm_test.sh boots; a
// second raw socket plays the Xsens MTi. Every check prints one line
// "CHECK PASS|FAIL <name>: <detail>" and the run ends with
// "TRAVD_VM_RESULT PASS" or "TRAVD_VM_RESULT FAIL", which the host parses.
// Notes ("NOTE ...") report what vcan cannot exercise.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "acquire/can_imu.hpp"
#include "vm_can_socket.hpp"
#include "core/angles.hpp"

extern char** environ;

namespace {

using travd::vmtest::BusSocket;

using travd::CanFrame;
using travd::CanImuReader;
using travd::GravitySource;

constexpr double kG = 9.81;
int g_failures = 0;
int g_checks = 0;

void check(bool ok, const std::string& name, const std::string& detail) {
  ++g_checks;
  if (!ok) ++g_failures;
  std::printf("CHECK %s %s: %s\n", ok ? "PASS" : "FAIL", name.c_str(), detail.c_str());
  std::fflush(stdout);
}

void note(const std::string& text) {
  std::printf("NOTE %s\n", text.c_str());
  std::fflush(stdout);
}

std::string num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.4g", v);
  return buffer;
}
std::string num(std::uint64_t v) { return std::to_string(v); }

double rad(double deg) { return travd::radians_from_degrees(deg); }

Eigen::Matrix3d forward_left_up_to_optical() {
  Eigen::Matrix3d r;
  r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return r;
}

// Raw socket that plays the IMU (or anything else on the bus).
void pump(CanImuReader& reader, double duration_s) {
  const double end_s = CanImuReader::monotonic_now_s() + duration_s;
  while (CanImuReader::monotonic_now_s() < end_s) reader.poll_once(5);
}

void drain_reader(CanImuReader& reader) {
  while (reader.poll_once(20) > 0) {
  }
}

Eigen::Quaterniond tilt(double roll_deg, double pitch_deg, double yaw_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(rad(yaw_deg), Eigen::Vector3d::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(rad(pitch_deg), Eigen::Vector3d::UnitY())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(rad(roll_deg), Eigen::Vector3d::UnitX()));
}

// Gravity in the camera frame for an IMU with this orientation, derived
// independently of the estimator (rotate world "down" into the sensor).
Eigen::Vector3d expected_gravity_cam(const Eigen::Quaterniond& imu_to_world) {
  return forward_left_up_to_optical() * (imu_to_world.conjugate() * Eigen::Vector3d(0, 0, -kG));
}

pid_t spawn(const std::vector<std::string>& argv_strings) {
  std::vector<char*> argv;
  for (const auto& s : argv_strings) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

// Exit code, or -1 when it could not run or did not exit normally.
int wait_for(pid_t pid) {
  if (pid < 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run_command(const std::vector<std::string>& argv_strings) { return wait_for(spawn(argv_strings)); }

std::string hex(const CanFrame& frame) {
  char buffer[32];
  std::string out;
  std::snprintf(buffer, sizeof(buffer), "%03X#", frame.id);
  out = buffer;
  for (int i = 0; i < frame.length_bytes; ++i) {
    std::snprintf(buffer, sizeof(buffer), "%02X", frame.data[static_cast<std::size_t>(i)]);
    out += buffer;
  }
  return out;
}

travd::CanImuConfig base_config(const std::string& interface_name) {
  travd::CanImuConfig config;
  config.interface_name = interface_name;
  config.gravity.imu_to_camera_rotation = forward_left_up_to_optical();
  config.gravity.stale_after_s = 0.3;
  config.gravity.acceleration_time_constant_s = 0.05;
  config.poll_timeout_ms = 50;
  return config;
}

struct Timer {
  double start_s = CanImuReader::monotonic_now_s();
  [[nodiscard]] double elapsed_s() const { return CanImuReader::monotonic_now_s() - start_s; }
};

}  // namespace

int main(int argc, char** argv) {
  std::string interface_name = "vcan0";
  std::string cansend_path;
  std::string ip_path;
  std::string canimu_send_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--interface") interface_name = argv[i + 1];
    if (key == "--cansend") cansend_path = argv[i + 1];
    if (key == "--ip") ip_path = argv[i + 1];
    if (key == "--canimu-send") canimu_send_path = argv[i + 1];
  }
  const Timer total;
  std::printf("TRAVD_VM_TEST_START interface=%s\n", interface_name.c_str());
  std::fflush(stdout);

  const travd::CanImuConfig config = base_config(interface_name);
  const travd::XsensCanConfig& xs = config.xsens;
  BusSocket imu(interface_name, false);
  BusSocket monitor(interface_name, true);
  check(imu.ok() && monitor.ok(), "test sockets", "sender and monitor bound to " + interface_name);
  if (!imu.ok() || !monitor.ok()) {
    std::printf("TRAVD_VM_RESULT FAIL (no CAN sockets)\n");
    return 1;
  }

  // --- open + diagnostics -------------------------------------------------
  std::unique_ptr<CanImuReader> reader;
  try {
    reader = std::make_unique<CanImuReader>(config);
    check(true, "open", "CanImuReader bound to " + interface_name);
  } catch (const std::exception& e) {
    check(false, "open", e.what());
    std::printf("TRAVD_VM_RESULT FAIL (reader did not open)\n");
    return 1;
  }
  try {
    travd::CanImuConfig missing = config;
    missing.interface_name = "nosuchcan9";
    CanImuReader never(missing);
    check(false, "open missing interface", "opened an interface that does not exist");
  } catch (const travd::CanOpenError& e) {
    check(e.error_number() == ENODEV && std::string(e.what()).find("nosuchcan9") != std::string::npos,
          "open missing interface", e.what());
  }
  {
    const auto diagnostics = reader->controller();
    check(diagnostics.state == travd::CanControllerState::kUnavailable && !diagnostics.error_counters_available,
          "controller diagnostics on vcan", std::string("state=") + travd::to_string(diagnostics.state) +
                                                " berr=" + (diagnostics.error_counters_available ? "yes" : "no"));
  }

  // --- quaternion frames for a tilted IMU ---------------------------------
  const Eigen::Quaterniond tilted = tilt(20.0, -10.0, 35.0);
  const Eigen::Vector3d tilted_gravity = expected_gravity_cam(tilted);
  monitor.drain();
  {
    const Timer t;
    for (std::uint32_t i = 0; i < 20; ++i) {
      imu.send(travd::encode_xsens_sample_time(xs, 1000000u + i * 10000u));
      imu.send(travd::encode_xsens_status_word(xs, 0x2u));
      imu.send(travd::encode_xsens_quaternion(xs, tilted));
      imu.send(travd::encode_xsens_acceleration(xs, tilted.conjugate() * Eigen::Vector3d(0, 0, kG)));
      reader->poll_once(0);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    drain_reader(*reader);
    const auto s = reader->status(CanImuReader::monotonic_now_s());
    const double error_deg = travd::angle_between_deg(s.gravity.gravity_cam_mps2, tilted_gravity);
    check(s.decoder.quaternion_frames == 20 && s.decoder.acceleration_frames == 20 &&
              s.decoder.sample_time_frames == 20 && s.decoder.status_word_frames == 20,
          "frames by kind", "q=" + num(s.decoder.quaternion_frames) + " a=" + num(s.decoder.acceleration_frames) +
                                " t=" + num(s.decoder.sample_time_frames) + " s=" + num(s.decoder.status_word_frames));
    check(s.gravity.source == GravitySource::kOrientation && !s.gravity.stale && error_deg < 0.5,
          "quaternion gravity", "error " + num(error_deg) + " deg, |g|=" + num(s.gravity.gravity_cam_mps2.norm()) +
                                    " (" + num(t.elapsed_s()) + " s)");
    check(s.socket.frames_timed_at_read == 0 && s.gravity.age_s >= 0.0 && s.gravity.age_s < 1.0,
          "kernel receive timestamps", "timed at read " + num(s.socket.frames_timed_at_read) + ", age " +
                                           num(s.gravity.age_s) + " s");
    check(s.socket.read_errors == 0 && s.socket.short_reads == 0, "no read errors",
          "errors " + num(s.socket.read_errors) + ", short " + num(s.socket.short_reads));
    check(monitor.drain() == 80, "monitor saw the traffic", "80 frames expected");
  }

  // --- staleness ------------------------------------------------------------
  {
    const double last_send_s = CanImuReader::monotonic_now_s();
    const bool fresh = !reader->gravity(last_send_s).stale;
    pump(*reader, config.gravity.stale_after_s + 0.1);
    const auto late = reader->gravity(CanImuReader::monotonic_now_s());
    check(fresh && late.stale && late.gravity_cam_mps2.allFinite(), "stale after silence",
          "fresh right after sending: " + std::string(fresh ? "yes" : "no") + ", after " +
              num(config.gravity.stale_after_s + 0.1) + " s: stale=" + (late.stale ? "yes" : "no") +
              " age=" + num(late.age_s));
  }

  // --- acceleration only: low-pass gravity ----------------------------------
  {
    CanImuReader accel_reader(config);
    const Eigen::Quaterniond first = tilt(-15.0, 25.0, 0.0);
    const Eigen::Quaterniond second = tilt(10.0, 5.0, 0.0);
    const auto specific_force = [](const Eigen::Quaterniond& q) -> Eigen::Vector3d {
      return q.conjugate() * Eigen::Vector3d(0, 0, kG);
    };
    // Zero-mean vibration so the filter has something to average.
    const auto vibration = [](int i) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.1, -0.08, 0.1) * ((i % 2 == 0) ? 1.0 : -1.0);
    };
    for (int i = 0; i < 80; ++i) {
      imu.send(travd::encode_xsens_acceleration(xs, specific_force(first) + vibration(i)));
      accel_reader.poll_once(0);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    accel_reader.poll_once(0);
    auto s = accel_reader.status(CanImuReader::monotonic_now_s());
    const double first_error_deg = travd::angle_between_deg(s.gravity.gravity_cam_mps2, expected_gravity_cam(first));
    check(s.gravity.source == GravitySource::kAcceleration && !s.gravity.stale && first_error_deg < 0.5,
          "low-pass gravity (acceleration only)",
          "error " + num(first_error_deg) + " deg after " + num(s.decoder.acceleration_frames) + " frames");

    // One sample of a new attitude, at the usual rate, moves the estimate
    // only part of the way (alpha = 1 - exp(-dt / tau), about 0.1 here).
    imu.send(travd::encode_xsens_acceleration(xs, specific_force(second)));
    drain_reader(accel_reader);
    const Eigen::Vector3d after_one = accel_reader.gravity(CanImuReader::monotonic_now_s()).gravity_cam_mps2;
    const double to_first = travd::angle_between_deg(after_one, expected_gravity_cam(first));
    const double to_second = travd::angle_between_deg(after_one, expected_gravity_cam(second));
    check(to_first < to_second, "low-pass lags a step", num(to_first) + " deg from old, " + num(to_second) +
                                                            " deg from new attitude");
    for (int i = 0; i < 80; ++i) {
      imu.send(travd::encode_xsens_acceleration(xs, specific_force(second) + vibration(i)));
      accel_reader.poll_once(0);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    drain_reader(accel_reader);
    s = accel_reader.status(CanImuReader::monotonic_now_s());
    const double second_error_deg = travd::angle_between_deg(s.gravity.gravity_cam_mps2, expected_gravity_cam(second));
    check(second_error_deg < 0.5, "low-pass converges after a step", "error " + num(second_error_deg) + " deg");
    pump(accel_reader, config.gravity.stale_after_s + 0.1);
    check(accel_reader.gravity(CanImuReader::monotonic_now_s()).stale, "acceleration-only goes stale", "");
  }

  // --- malformed frames -----------------------------------------------------
  {
    const auto before = reader->status(0.0).decoder;
    CanFrame bad = travd::encode_xsens_acceleration(xs, Eigen::Vector3d(0, 0, kG));
    bad.length_bytes = 5;
    imu.send(bad);
    bad = travd::encode_xsens_quaternion(xs, tilted);
    bad.length_bytes = 7;
    imu.send(bad);
    bad = travd::encode_xsens_status_word(xs, 0x2u);
    bad.length_bytes = 8;
    imu.send(bad);
    bad = travd::encode_xsens_sample_time(xs, 1u);
    bad.length_bytes = 2;
    imu.send(bad);
    imu.send(travd::encode_xsens_quaternion(xs, tilted));
    drain_reader(*reader);
    const auto after = reader->status(CanImuReader::monotonic_now_s());
    check(after.decoder.malformed_frames - before.malformed_frames == 4 &&
              after.decoder.quaternion_frames - before.quaternion_frames == 1 && !after.gravity.stale,
          "wrong lengths counted, not fatal",
          "malformed +" + num(after.decoder.malformed_frames - before.malformed_frames) + ", valid quaternion +" +
              num(after.decoder.quaternion_frames - before.quaternion_frames));
  }

  // --- garbage ids: kernel filters vs. an unfiltered reader -----------------
  {
    travd::CanImuConfig survey_config = config;
    survey_config.kernel_id_filters = false;
    CanImuReader survey(survey_config);
    monitor.drain();
    const auto before = reader->status(0.0);
    const std::uint8_t payload[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    imu.send_raw(0x123, 8, payload);
    imu.send_raw(0x7FF, 6, payload);
    imu.send_raw(0x000, 1, payload);
    imu.send_raw(xs.acceleration_id | CAN_EFF_FLAG, 6, payload);  // 29-bit id with the same low bits
    imu.send_raw(xs.quaternion_id | CAN_RTR_FLAG, 8, nullptr);      // remote request on a known id
    drain_reader(*reader);
    drain_reader(survey);
    const auto after = reader->status(0.0);
    const auto surveyed = survey.status(0.0);
    const int on_bus = monitor.drain();
    check(on_bus == 5, "garbage reached the bus", num(static_cast<std::uint64_t>(on_bus)) + " of 5 seen by monitor");
    check(after.socket.frames_received == before.socket.frames_received &&
              after.decoder.unknown_id_frames == before.decoder.unknown_id_frames &&
              after.decoder.malformed_frames == before.decoder.malformed_frames,
          "kernel filters drop unrelated ids",
          "filtered reader received +" + num(after.socket.frames_received - before.socket.frames_received));
    check(surveyed.decoder.unknown_id_frames == 4 && surveyed.decoder.malformed_frames == 1 &&
              surveyed.socket.frames_received == 5,
          "unfiltered reader counts garbage", "unknown " + num(surveyed.decoder.unknown_id_frames) + ", malformed " +
                                                  num(surveyed.decoder.malformed_frames));
  }

  // --- error frames -----------------------------------------------------------
  {
    const auto before = reader->status(0.0).error_frames;
    std::uint8_t controller[8] = {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0};
    std::uint8_t counts[8] = {0, 0, 0, 0, 0, 0, 100, 5};
    const int e1 = imu.send_raw(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, controller);
    const int e2 = imu.send_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC, nullptr);
    const int e3 = imu.send_raw(CAN_ERR_FLAG | CAN_ERR_CNT | CAN_ERR_CRTL, CAN_ERR_DLC, counts);
    drain_reader(*reader);
    const auto after = reader->status(0.0).error_frames;
    if (e1 != 0 || e2 != 0 || e3 != 0) {
      note(std::string("vcan refused injected error frames: ") + std::strerror(e1 != 0 ? e1 : (e2 != 0 ? e2 : e3)));
    } else if (after.error_frames == before.error_frames) {
      note("injected error frames were not delivered on vcan; error counting untested here");
    } else {
      check(after.error_frames - before.error_frames == 3 &&
                after.count(travd::CanErrorClass::kController) - before.count(travd::CanErrorClass::kController) ==
                    2 &&
                after.count(travd::CanErrorClass::kBusOff) - before.count(travd::CanErrorClass::kBusOff) == 1 &&
                after.have_error_counts && after.last_tx_error_count == 100 && after.last_rx_error_count == 5,
            "error frames counted by class",
            "frames +" + num(after.error_frames - before.error_frames) + ", controller +" +
                num(after.count(travd::CanErrorClass::kController) -
                    before.count(travd::CanErrorClass::kController)) +
                ", bus-off +" +
                num(after.count(travd::CanErrorClass::kBusOff) - before.count(travd::CanErrorClass::kBusOff)) +
                ", tx/rx counts " + num(static_cast<std::uint64_t>(after.last_tx_error_count)) + "/" +
                num(static_cast<std::uint64_t>(after.last_rx_error_count)));
    }
    // Error frames must not be mistaken for IMU data.
    check(reader->status(0.0).decoder.unknown_id_frames == 0, "error frames kept out of the decoder", "");
  }

  // --- frames from another process (can-utils) -------------------------------
  if (!cansend_path.empty() && ::access(cansend_path.c_str(), X_OK) == 0) {
    const Eigen::Quaterniond other = tilt(-35.0, 12.0, -80.0);
    const auto before = reader->status(0.0).decoder.quaternion_frames;
    const int rc = run_command({cansend_path, interface_name, hex(travd::encode_xsens_quaternion(xs, other))});
    drain_reader(*reader);
    const auto s = reader->status(CanImuReader::monotonic_now_s());
    const double error_deg = travd::angle_between_deg(s.gravity.gravity_cam_mps2, expected_gravity_cam(other));
    check(rc == 0 && s.decoder.quaternion_frames == before + 1 && error_deg < 0.5, "frame from cansend",
          "cansend rc " + std::to_string(rc) + ", error " + num(error_deg) + " deg");
  } else {
    note("cansend not in the image; cross-process frame not tested");
  }

  // --- a realistic 100 Hz group stream from tools/canimu -----------------------
  if (!canimu_send_path.empty() && ::access(canimu_send_path.c_str(), X_OK) == 0) {
    CanImuReader stream_reader(config);
    const double roll_deg = 12.0;
    const double pitch_deg = -7.0;
    const pid_t sender = spawn({canimu_send_path, "--interface", interface_name, "--rate-hz", "100", "--duration-s",
                                "0.5", "--roll-deg", "12", "--pitch-deg", "-7", "--yaw-deg", "60", "--noise-mps2",
                                "0.05"});
    pump(stream_reader, 0.8);
    const int rc = wait_for(sender);
    drain_reader(stream_reader);
    const auto s = stream_reader.status(CanImuReader::monotonic_now_s());
    const double error_deg =
        travd::angle_between_deg(s.gravity.gravity_cam_mps2, expected_gravity_cam(tilt(roll_deg, pitch_deg, 60.0)));
    check(rc == 0 && s.decoder.quaternion_frames == 50 && s.decoder.acceleration_frames == 50 &&
              s.decoder.sample_time_frames == 50 && s.decoder.status_word_frames == 50 && error_deg < 0.5,
          "canimu_send stream", "rc " + std::to_string(rc) + ", q=" + num(s.decoder.quaternion_frames) +
                                    " a=" + num(s.decoder.acceleration_frames) + ", error " + num(error_deg) + " deg");
  } else {
    note("canimu_send not in the image; tool stream not tested");
  }

  // --- interface down/up: steady-state errors are counted, not thrown --------
  if (!ip_path.empty() && ::access(ip_path.c_str(), X_OK) == 0) {
    const auto before = reader->status(0.0).socket;
    const int down_rc = run_command({ip_path, "link", "set", "down", interface_name});
    pump(*reader, 0.1);
    const auto mid = reader->status(0.0).socket;
    const int up_rc = run_command({ip_path, "link", "set", "up", interface_name});
    // The sender's socket holds the ENETDOWN too and reports it on its next write.
    if (imu.send(travd::encode_xsens_quaternion(xs, tilted)) == ENETDOWN) {
      imu.send(travd::encode_xsens_quaternion(xs, tilted));
    }
    drain_reader(*reader);
    const auto after = reader->status(CanImuReader::monotonic_now_s());
    check(down_rc == 0 && up_rc == 0 && mid.read_errors > before.read_errors && mid.last_errno == ENETDOWN,
          "interface down counted", "read errors +" + num(mid.read_errors - before.read_errors) +
                                        ", last errno " + std::to_string(mid.last_errno) + " (" +
                                        std::strerror(mid.last_errno) + ")");
    check(!after.gravity.stale && after.socket.frames_received > mid.frames_received, "reader recovers after up",
          "frames +" + num(after.socket.frames_received - mid.frames_received));
  } else {
    note("ip not in the image; interface down/up not tested");
  }

  // --- kernel queue overflow ---------------------------------------------------
  {
    CanImuReader slow(config);
    const std::uint32_t sent = 3000;
    for (std::uint32_t i = 0; i < sent; ++i) imu.send(travd::encode_xsens_sample_time(xs, i));
    drain_reader(slow);
    // The kernel reports the drop count with the next frame it queues.
    imu.send(travd::encode_xsens_sample_time(xs, sent));
    drain_reader(slow);
    const auto s = slow.status(0.0);
    const std::uint64_t accounted = s.socket.frames_received + s.socket.kernel_dropped_frames;
    check(s.socket.kernel_dropped_frames > 0 && accounted <= sent + 1, "kernel drops reported (SO_RXQ_OVFL)",
          "sent " + num(static_cast<std::uint64_t>(sent + 1)) + ", received " + num(s.socket.frames_received) +
              ", dropped " + num(s.socket.kernel_dropped_frames));
  }

  // --- a polling thread stops within one poll timeout -----------------------
  {
    CanImuReader threaded(config);
    std::jthread worker([&threaded](const std::stop_token& stop) { threaded.run(stop); });
    for (int i = 0; i < 10; ++i) {
      imu.send(travd::encode_xsens_quaternion(xs, tilted));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const Timer stop_timer;
    worker.request_stop();
    worker.join();
    const double stop_s = stop_timer.elapsed_s();
    const auto s = threaded.status(CanImuReader::monotonic_now_s());
    check(s.decoder.quaternion_frames == 10 && stop_s < config.poll_timeout_ms * 1e-3 + 0.2,
          "thread stops", "handled " + num(s.decoder.quaternion_frames) + " frames, stopped in " + num(stop_s) + " s");
  }

  std::printf("TRAVD_VM_TEST_TIME %.2f s\n", total.elapsed_s());
  if (g_failures == 0) {
    std::printf("TRAVD_VM_RESULT PASS (%d checks)\n", g_checks);
  } else {
    std::printf("TRAVD_VM_RESULT FAIL (%d of %d checks failed)\n", g_failures, g_checks);
  }
  std::fflush(stdout);
  return g_failures == 0 ? 0 : 1;
}
