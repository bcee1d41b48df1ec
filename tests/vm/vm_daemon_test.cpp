// In-VM test of the whole daemon: the real travd binary, replaying a simulated
// sequence, with its gravity from an Xsens IMU on vcan0 played by this program.
//
// Runs inside the initramfs that run_vm_test.sh boots (--daemon, --data-dir).
// This program writes travd's config, starts travd, sends Xsens quaternion
// frames at 100 Hz from its own raw CAN socket and watches the daemon from
// the outside only, the way a controller and a field engineer would: the map
// in shared memory (travd_shm_read) and the status socket ({"cmd":"status"}).
// Every check prints "CHECK PASS|FAIL <name>: <detail>"; the run ends with
// "TRAVD_VM_RESULT PASS|FAIL" and the daemon's own output as "DAEMON <line>",
// which the host parses and shows.
//
// Arguments: --interface NAME (vcan0), --ip PATH (to create the interface when
// the init script did not), --daemon PATH (travd), --data-dir DIR (holds the
// travd-sim sequence in DIR/seq). Unknown arguments are ignored, so the init
// script can pass the same ones as to vm_can_test.
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "acquire/xsens_can.hpp"
#include "vm_can_socket.hpp"
#include "travd/travd_shm.h"
#include "core/angles.hpp"

extern char** environ;

namespace {

using nlohmann::json;

constexpr double kG = 9.81;
constexpr const char* kShmName = "/travd_vm_map";
constexpr const char* kStatusSocket = "/tmp/travd-status.sock";
constexpr const char* kConfigPath = "/tmp/travd-vm.toml";
constexpr const char* kDaemonLog = "/tmp/travd.log";
constexpr double kStaleAfterS = 0.3;
// Under software emulation the daemon is much slower than on hardware; these
// bound waits for things that take milliseconds natively.
constexpr double kFirstMapTimeoutS = 30.0;
constexpr double kSettleTimeoutS = 5.0;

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
std::string hex(std::uint32_t v) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "0x%x", v);
  return buffer;
}

double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void sleep_s(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

// Polls predicate every 20 ms until it holds or timeout_s passes; returns the
// seconds it took, or nullopt on timeout.
std::optional<double> wait_until(double timeout_s, const std::function<bool()>& predicate) {
  const double start = now_s();
  while (true) {
    if (predicate()) return now_s() - start;
    if (now_s() - start > timeout_s) return std::nullopt;
    sleep_s(0.02);
  }
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return travd::angle_between_deg(a, b); }

// ------------------------------------------------------------------ the IMU

// The IMU's stand-in: a send-only raw CAN socket (vm_can_socket.hpp).
class CanSender : public travd::vmtest::BusSocket {
 public:
  explicit CanSender(const std::string& interface_name) : BusSocket(interface_name, false) {}
};

// Plays the MTi's 100 Hz output group (SampleTime, StatusWord with
// FilterValid, Quaternion) on its own thread, so the daemon sees a steady
// stream while the main thread checks; it can be silenced and re-aimed.
class ImuStream {
 public:
  ImuStream(const std::string& interface_name, const travd::XsensCanConfig& xsens, const Eigen::Quaterniond& q)
      : socket_(interface_name), xsens_(xsens), imu_to_world_(q) {}
  ~ImuStream() { stop(); }
  ImuStream(const ImuStream&) = delete;
  ImuStream& operator=(const ImuStream&) = delete;

  [[nodiscard]] bool ok() const { return socket_.ok(); }
  void start() {
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    quit_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  void set_sending(bool sending) { sending_.store(sending); }
  void set_orientation(const Eigen::Quaterniond& q) {
    const std::lock_guard lock(mutex_);
    imu_to_world_ = q;
  }
  [[nodiscard]] std::uint64_t groups_sent() const { return groups_.load(); }
  [[nodiscard]] std::uint64_t send_errors() const { return errors_.load(); }

 private:
  void run() {
    using Clock = std::chrono::steady_clock;
    constexpr auto kPeriod = std::chrono::milliseconds(10);
    auto next = Clock::now();
    std::uint32_t ticks = 0;
    while (!quit_.load()) {
      next += kPeriod;
      ticks += 10000;  // 10 ms in 1 us ticks
      if (sending_.load()) {
        Eigen::Quaterniond q;
        {
          const std::lock_guard lock(mutex_);
          q = imu_to_world_;
        }
        int rc = socket_.send(travd::encode_xsens_sample_time(xsens_, ticks));
        rc |= socket_.send(travd::encode_xsens_status_word(xsens_, 0x2u));
        rc |= socket_.send(travd::encode_xsens_quaternion(xsens_, q));
        if (rc != 0) errors_.fetch_add(1);
        groups_.fetch_add(1);
      }
      // A late wake-up (emulation) must not turn into a burst of catch-up frames.
      const auto now = Clock::now();
      if (next < now) next = now;
      std::this_thread::sleep_until(next);
    }
  }

  CanSender socket_;
  travd::XsensCanConfig xsens_;
  std::mutex mutex_;
  Eigen::Quaterniond imu_to_world_;
  std::atomic<bool> sending_{true};
  std::atomic<bool> quit_{false};
  std::atomic<std::uint64_t> groups_{0};
  std::atomic<std::uint64_t> errors_{0};
  std::thread thread_;
};

// ------------------------------------------------------------------ the map

// A controller's read-only view of the daemon's segment.
class ShmView {
 public:
  ~ShmView() {
    if (base_ != nullptr) ::munmap(base_, size_);
  }
  ShmView() = default;
  ShmView(const ShmView&) = delete;
  ShmView& operator=(const ShmView&) = delete;

  // True once the segment exists and is mapped.
  bool open(const char* name) {
    if (base_ != nullptr) return true;
    const int fd = ::shm_open(name, O_RDONLY, 0);
    if (fd < 0) return false;
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(TRAVD_SHM_HEADER_SIZE)) {
      ::close(fd);
      return false;  // not sized yet
    }
    size_ = static_cast<std::size_t>(st.st_size);
    void* base = ::mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd, 0);
    ::close(fd);  // the mapping keeps the segment alive, even after unlink
    if (base == MAP_FAILED) return false;
    base_ = base;
    copy_.assign((size_ + 7) / 8, 0);
    return true;
  }

  // A consistent snapshot, or false when none could be had (writer busy
  // every time, or not a travd map yet).
  bool read() {
    if (base_ == nullptr) return false;
    for (int attempt = 0; attempt < 200; ++attempt) {
      if (travd_shm_read(base_, copy_.data(), copy_.size() * 8) == 0) return true;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    return false;
  }
  [[nodiscard]] const travd_shm_header& header() const {
    return *reinterpret_cast<const travd_shm_header*>(copy_.data());
  }
  // Cells of the snapshot in one state, counted from the cells themselves.
  [[nodiscard]] std::uint32_t cells_in_state(std::uint8_t state) const {
    const travd_shm_header& h = header();
    const travd_shm_cell* cells = travd_shm_cells(copy_.data());
    std::uint32_t n = 0;
    for (std::size_t i = 0; i < static_cast<std::size_t>(h.width_cells) * h.height_cells; ++i) {
      if (cells[i].state == state) ++n;
    }
    return n;
  }
  // Camera orientation (camera optical frame -> map frame) of the snapshot.
  [[nodiscard]] Eigen::Quaterniond camera_to_map() const {
    const travd_shm_header& h = header();
    return {h.robot_qw, h.robot_qx, h.robot_qy, h.robot_qz};
  }

 private:
  void* base_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::uint64_t> copy_;
};

std::string describe(const travd_shm_header& h) {
  return "map_sequence " + num(h.map_sequence) + ", degraded " + hex(h.degraded_bits) + ", traversable " +
         num(static_cast<std::uint64_t>(h.count_traversable)) + ", non-traversable " +
         num(static_cast<std::uint64_t>(h.count_non_traversable));
}

// ------------------------------------------------------------ status socket

// One {"cmd":"status"} round trip; nullopt (with why) when it failed.
std::optional<json> ask_status(std::string* why) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    *why = std::string("socket: ") + std::strerror(errno);
    return std::nullopt;
  }
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof(address.sun_path), "%s", kStatusSocket);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    *why = std::string("connect: ") + std::strerror(errno);
    ::close(fd);
    return std::nullopt;
  }
  const std::string request = "{\"cmd\":\"status\"}\n";
  if (::write(fd, request.data(), request.size()) != static_cast<ssize_t>(request.size())) {
    *why = std::string("write: ") + std::strerror(errno);
    ::close(fd);
    return std::nullopt;
  }
  std::string line;
  const double deadline = now_s() + 3.0;
  char buffer[4096];
  while (line.find('\n') == std::string::npos) {
    const double left_s = deadline - now_s();
    if (left_s <= 0) {
      *why = "no reply line within 3 s";
      ::close(fd);
      return std::nullopt;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left_s * 1000) + 1) <= 0) continue;
    const ssize_t got = ::read(fd, buffer, sizeof(buffer));
    if (got <= 0) {
      *why = got == 0 ? "connection closed before a full line" : std::string("read: ") + std::strerror(errno);
      ::close(fd);
      return std::nullopt;
    }
    line.append(buffer, static_cast<std::size_t>(got));
  }
  ::close(fd);
  try {
    return json::parse(line.substr(0, line.find('\n')));
  } catch (const std::exception& e) {
    *why = std::string("reply is not JSON: ") + e.what();
    return std::nullopt;
  }
}

// Value at a path like "can/frames_received", or null.
json at(const json& doc, const std::string& path) {
  const json* node = &doc;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    const std::string key = path.substr(start, end - start);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
    start = end + 1;
  }
  return *node;
}
std::uint64_t counter(const json& doc, const std::string& path) {
  const json v = at(doc, path);
  return v.is_number_unsigned() || v.is_number_integer() ? v.get<std::uint64_t>() : 0;
}
std::string text(const json& doc, const std::string& path) {
  const json v = at(doc, path);
  return v.is_string() ? v.get<std::string>() : v.dump();
}
bool flag(const json& doc, const std::string& path, bool when_missing) {
  const json v = at(doc, path);
  return v.is_boolean() ? v.get<bool>() : when_missing;
}

// ------------------------------------------------------------ the sequence

// Camera orientation (optical frame -> world, z up) of the sequence's first
// pose; travd-sim keeps it constant while the robot drives straight.
std::optional<Eigen::Quaterniond> first_orientation(const std::string& path, std::string* why) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t = 0, x = 0, y = 0, z = 0, qx = 0, qy = 0, qz = 0, qw = 0;
    if (!(fields >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) break;
    return Eigen::Quaterniond(qw, qx, qy, qz).normalized();
  }
  *why = "no pose line in " + path;
  return std::nullopt;
}

// Mean specific force over the sequence (camera optical frame).
std::optional<Eigen::Vector3d> mean_specific_force(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t = 0, ax = 0, ay = 0, az = 0;
    if (!(fields >> t >> ax >> ay >> az)) return std::nullopt;
    sum += Eigen::Vector3d(ax, ay, az);
    ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

// ------------------------------------------------------------ processes

bool interface_up(const std::string& name) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ifreq request{};
  std::snprintf(request.ifr_name, sizeof(request.ifr_name), "%s", name.c_str());
  const bool up = ::ioctl(fd, SIOCGIFFLAGS, &request) == 0 && (request.ifr_flags & IFF_UP) != 0;
  ::close(fd);
  return up;
}

int run_command(const std::vector<std::string>& argv_strings) {
  std::vector<char*> argv;
  for (const auto& s : argv_strings) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// travd with stdout and stderr into kDaemonLog.
pid_t start_daemon(const std::string& travd_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, kDaemonLog, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<std::string> args = {travd_path, "run", "--config", kConfigPath};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Exit status text of a child that ended, e.g. "exit 0" or "signal 9".
std::string exit_text(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

// Non-blocking: the child's status if it has ended.
std::optional<int> reap(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == pid) return status;
  return std::nullopt;
}

// The daemon's output, with runs of one repeated line collapsed so a chatty
// library cannot push the daemon's own messages out of the host's view.
void dump_daemon_log() {
  std::ifstream in(kDaemonLog);
  std::string line;
  std::string previous;
  int repeats = 0;
  int printed = 0;
  const auto flush_repeats = [&] {
    if (repeats > 0) std::printf("DAEMON (previous line %d more times)\n", repeats);
    repeats = 0;
  };
  while (std::getline(in, line) && printed < 200) {
    if (line == previous) {
      ++repeats;
      continue;
    }
    flush_repeats();
    std::printf("DAEMON %s\n", line.c_str());
    previous = line;
    ++printed;
  }
  flush_repeats();
  std::fflush(stdout);
}

void write_config(const std::string& sequence_dir, const std::string& interface_name) {
  std::ofstream out(kConfigPath);
  out << "# Written by vm_daemon_test: replay a simulated sequence, gravity from the CAN IMU.\n"
      << "[daemon]\nsource = \"replay\"\ngravity = \"imu\"\ngravity_fallback = \"none\"\n"
      << "[replay]\nsequence_dir = \"" << sequence_dir << "\"\npacing = \"realtime\"\nloop = true\n"
      // No pose: the camera sits at the map origin and its orientation comes
      // from gravity alone, so what the map looks like depends on the IMU.
      << "[pose]\nsource = \"none\"\n"
      << "[can]\ninterface = \"" << interface_name << "\"\nstale_after_s = " << kStaleAfterS
      << "\nimu_axes_in_camera = \"x,y,z\"\n"
      << "[shm]\nenabled = true\nname = \"" << kShmName << "\"\nwidth_cells = 200\nheight_cells = 200\n"
      << "[udp]\nenabled = false\n"
      << "[status]\nenabled = true\nsocket_path = \"" << kStatusSocket << "\"\n";
}

int finish(double start_s) {
  std::printf("TRAVD_VM_TEST_TIME %.2f s\n", now_s() - start_s);
  if (g_failures == 0) {
    std::printf("TRAVD_VM_RESULT PASS (%d checks)\n", g_checks);
  } else {
    std::printf("TRAVD_VM_RESULT FAIL (%d of %d checks failed)\n", g_failures, g_checks);
  }
  std::fflush(stdout);
  return g_failures == 0 ? 0 : 1;
}

// Gravity the IMU reports in the camera frame for imu_to_world, with the IMU's
// axes along the camera's (imu_axes_in_camera = "x,y,z"): world "down"
// rotated into the sensor, as the MTi's quaternion convention defines.
Eigen::Vector3d imu_gravity_cam(const Eigen::Quaterniond& imu_to_world) {
  return imu_to_world.conjugate() * Eigen::Vector3d(0, 0, -kG);
}

// How far the map's camera orientation is from putting this camera-frame
// gravity straight down the map's -z, in degrees.
double levelling_error_deg(const Eigen::Quaterniond& camera_to_map, const Eigen::Vector3d& gravity_cam) {
  return angle_deg(camera_to_map * gravity_cam, Eigen::Vector3d(0, 0, -1));
}

}  // namespace

int main(int argc, char** argv) {
  std::string interface_name = "vcan0";
  std::string ip_path;
  std::string travd_path = "/bin/travd";
  std::string data_dir = "/data";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--interface") interface_name = argv[i + 1];
    if (key == "--ip") ip_path = argv[i + 1];
    if (key == "--daemon") travd_path = argv[i + 1];
    if (key == "--data-dir") data_dir = argv[i + 1];
  }
  const double start_s = now_s();
  std::printf("TRAVD_VM_TEST_START interface=%s daemon=%s\n", interface_name.c_str(), travd_path.c_str());
  std::fflush(stdout);

  // --- the bus ---------------------------------------------------------------
  if (::if_nametoindex(interface_name.c_str()) == 0 && !ip_path.empty()) {
    run_command({ip_path, "link", "add", "dev", interface_name, "type", "vcan"});
  }
  if (!interface_up(interface_name) && !ip_path.empty()) run_command({ip_path, "link", "set", "up", interface_name});
  check(interface_up(interface_name), "bus up", interface_name + " exists and is up");

  // --- what the IMU must say ---------------------------------------------------
  const std::string sequence_dir = data_dir + "/seq";
  std::string why;
  const auto camera_to_world = first_orientation(sequence_dir + "/groundtruth.txt", &why);
  const auto specific_force = mean_specific_force(sequence_dir + "/accelerometer.txt");
  if (!camera_to_world || !specific_force) {
    check(false, "sequence", camera_to_world ? "no accelerometer.txt samples" : why);
    return finish(start_s);
  }
  // With the IMU's axes along the camera's, an IMU rigidly mounted on the
  // camera reports the camera's own orientation as imu_to_world.
  const Eigen::Quaterniond imu_to_world = *camera_to_world;
  const Eigen::Vector3d expected_gravity_cam = imu_gravity_cam(imu_to_world);
  // Cross-check the convention against the simulated accelerometer, which
  // reads the negative of gravity (plus noise).
  check(angle_deg(expected_gravity_cam, -*specific_force) < 1.0, "sequence gravity",
        "IMU gravity (" + num(expected_gravity_cam.x()) + ", " + num(expected_gravity_cam.y()) + ", " +
            num(expected_gravity_cam.z()) + ") vs accelerometer.txt: " +
            num(angle_deg(expected_gravity_cam, -*specific_force)) + " deg apart");

  const travd::XsensCanConfig xsens;  // the daemon's defaults
  ImuStream imu(interface_name, xsens, imu_to_world);
  CanSender garbage(interface_name);
  check(imu.ok() && garbage.ok(), "test sockets", "IMU and garbage senders bound to " + interface_name);
  if (!imu.ok() || !garbage.ok()) return finish(start_s);
  imu.start();

  // --- start the daemon ---------------------------------------------------------
  write_config(sequence_dir, interface_name);
  const double spawn_s = now_s();
  const pid_t daemon = start_daemon(travd_path);
  check(daemon > 0, "daemon started", travd_path + " pid " + std::to_string(daemon));
  if (daemon <= 0) return finish(start_s);
  bool daemon_alive = true;
  // Stops the run with the daemon's output when it died early.
  const auto died = [&]() -> bool {
    if (!daemon_alive) return true;
    if (const auto status = reap(daemon)) {
      daemon_alive = false;
      check(false, "daemon alive", "travd ended early: " + exit_text(*status));
      return true;
    }
    return false;
  };
  const auto abort_run = [&]() {
    imu.stop();
    if (!died()) {
      ::kill(daemon, SIGKILL);
      ::waitpid(daemon, nullptr, 0);
    }
    dump_daemon_log();
    return finish(start_s);
  };

  ShmView map;
  const auto first_map_s = wait_until(kFirstMapTimeoutS, [&] {
    if (died()) return true;
    return map.open(kShmName) && map.read() && map.header().map_sequence > 0;
  });
  if (!daemon_alive) return abort_run();
  check(first_map_s.has_value(), "first map in shm",
        first_map_s ? num(now_s() - spawn_s) + " s after start, " + describe(map.header())
                    : "no map within " + num(kFirstMapTimeoutS) + " s");
  if (!first_map_s) return abort_run();
  check(map.header().writer_pid == static_cast<std::uint32_t>(daemon), "segment written by this daemon",
        "writer_pid " + num(static_cast<std::uint64_t>(map.header().writer_pid)));

  // --- steady state: IMU fresh ---------------------------------------------------
  // The first frames may be fused before the first quaternion arrived;
  // wait for a map that has both kinds of cells and a trusted pose.
  const auto healthy_s = wait_until(kSettleTimeoutS, [&] {
    if (died() || !map.read()) return died();
    const travd_shm_header& h = map.header();
    return (h.degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) == 0 && h.count_traversable > 0 &&
           h.count_non_traversable > 0;
  });
  if (!daemon_alive) return abort_run();
  const std::uint64_t healthy_sequence = map.header().map_sequence;
  check(healthy_s.has_value(), "map with IMU gravity",
        (healthy_s ? "after " + num(*healthy_s) + " s: " : "not within " + num(kSettleTimeoutS) + " s: ") +
            describe(map.header()));
  {
    const std::uint32_t traversable = map.cells_in_state(TRAVD_SHM_STATE_TRAVERSABLE);
    const std::uint32_t blocked = map.cells_in_state(TRAVD_SHM_STATE_NON_TRAVERSABLE);
    check(traversable == map.header().count_traversable && blocked == map.header().count_non_traversable,
          "header counts match cells",
          "cells " + num(static_cast<std::uint64_t>(traversable)) + " / " + num(static_cast<std::uint64_t>(blocked)));
    const double error_deg = levelling_error_deg(map.camera_to_map(), expected_gravity_cam);
    check(error_deg < 0.5, "map levelled by IMU gravity",
          "camera_to_map * IMU gravity is " + num(error_deg) + " deg from map down");
  }
  sleep_s(1.0);
  map.read();
  check(map.header().map_sequence > healthy_sequence &&
            (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) == 0,
        "maps keep coming", "+" + num(map.header().map_sequence - healthy_sequence) + " in 1 s, degraded " +
                                hex(map.header().degraded_bits));

  json status;
  {
    const auto reply = ask_status(&why);
    check(reply.has_value(), "status socket", reply ? "state " + text(*reply, "state") : why);
    if (!reply) return abort_run();
    status = *reply;
    check(counter(status, "can/frames_received") > 0 && counter(status, "can/quaternion_frames") > 0,
          "status: CAN frames", "frames_received " + num(counter(status, "can/frames_received")) +
                                    ", quaternion_frames " + num(counter(status, "can/quaternion_frames")) +
                                    " (sent " + num(imu.groups_sent()) + " groups)");
    check(text(status, "gravity/imu/source") == "orientation" && !flag(status, "gravity/stale", true) &&
              !flag(status, "gravity/imu/stale", true) && text(status, "gravity/source") == "imu",
          "status: IMU gravity fresh",
          "gravity.source " + text(status, "gravity/source") + ", imu.source " + text(status, "gravity/imu/source") +
              ", stale " + text(status, "gravity/stale") + ", imu.stale " + text(status, "gravity/imu/stale"));
    const json g = at(status, "gravity/imu/gravity_cam_mps2");
    double error_deg = std::numeric_limits<double>::quiet_NaN();
    if (g.is_array() && g.size() == 3) {
      error_deg = angle_deg(Eigen::Vector3d(g[0].get<double>(), g[1].get<double>(), g[2].get<double>()),
                            expected_gravity_cam);
    }
    check(error_deg < 0.5, "status: IMU gravity direction", g.dump() + ", " + num(error_deg) + " deg off");
    check(text(status, "state") == "running" && counter(status, "can/read_errors") == 0 &&
              counter(status, "can/malformed_frames") == 0,
          "status: running, clean bus",
          "state " + text(status, "state") + ", read_errors " + num(counter(status, "can/read_errors")) +
              ", malformed " + num(counter(status, "can/malformed_frames")));
  }

  // --- IMU silent: the map must be flagged ------------------------------------------
  {
    imu.set_sending(false);
    const double silent_from_s = now_s();
    std::optional<double> flagged_after_s;
    std::uint64_t sequence_at_flag = 0;
    // Watch the whole second of silence: note when the flag first shows.
    while (now_s() - silent_from_s < 1.0) {
      if (map.read() && (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) != 0 &&
          !flagged_after_s) {
        flagged_after_s = now_s() - silent_from_s;
        sequence_at_flag = map.header().map_sequence;
      }
      sleep_s(0.01);
    }
    const auto reply = ask_status(&why);
    map.read();
    const bool still_flagged = (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) != 0;
    check(flagged_after_s.has_value() && still_flagged, "silent IMU flags the map",
          (flagged_after_s ? "POSE_UNRELIABLE " + num(*flagged_after_s) + " s after the last frame (stale_after_s " +
                                 num(kStaleAfterS) + ")"
                           : "POSE_UNRELIABLE not set within 1 s") +
              "; now " + describe(map.header()));
    // Under emulation, on a busy host, a map can take longer than the rest of
    // that second: wait for the next one (up to 5 s), still flagged.
    for (const double until_s = now_s() + 5.0;
         now_s() < until_s && !(map.read() && map.header().map_sequence > sequence_at_flag);) {
      sleep_s(0.02);
    }
    check(map.header().map_sequence > sequence_at_flag && sequence_at_flag > 0, "flagged maps still published",
          "map_sequence " + num(sequence_at_flag) + " -> " + num(map.header().map_sequence));
    bool reason_listed = false;
    if (reply) {
      const json reasons = at(*reply, "degraded/reasons");
      reason_listed = reasons.is_array() && std::find(reasons.begin(), reasons.end(), "pose_unreliable") != reasons.end();
    }
    check(reply && flag(*reply, "gravity/stale", false) && flag(*reply, "gravity/imu/stale", false) && reason_listed,
          "status: gravity stale",
          reply ? "stale " + text(*reply, "gravity/stale") + ", imu.stale " + text(*reply, "gravity/imu/stale") +
                      ", imu.age_s " + text(*reply, "gravity/imu/age_s") + ", reasons " +
                      at(*reply, "degraded/reasons").dump()
                : why);
  }

  // --- IMU back: the flag must clear ---------------------------------------------------
  {
    imu.set_sending(true);
    const auto cleared_s = wait_until(kSettleTimeoutS, [&] {
      return map.read() && (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) == 0;
    });
    check(cleared_s.has_value(), "IMU back clears the flag",
          (cleared_s ? "after " + num(*cleared_s) + " s: " : "not within " + num(kSettleTimeoutS) + " s: ") +
              describe(map.header()));
    sleep_s(0.3);  // a fresh status snapshot (housekeeping runs every 0.1 s)
    const auto reply = ask_status(&why);
    check(reply && !flag(*reply, "gravity/stale", true) && text(*reply, "gravity/imu/source") == "orientation",
          "status: gravity fresh again",
          reply ? "stale " + text(*reply, "gravity/stale") + ", imu.source " + text(*reply, "gravity/imu/source")
                : why);
  }

  // --- a new attitude: the map follows the IMU ------------------------------------------
  {
    // The IMU now reports the camera rolled 8 deg about its optical axis;
    // the daemon must level the camera by that gravity, not the old one.
    const Eigen::Quaterniond rolled =
        imu_to_world * Eigen::Quaterniond(Eigen::AngleAxisd(travd::radians_from_degrees(8.0), Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d rolled_gravity = imu_gravity_cam(rolled);
    imu.set_orientation(rolled);
    const auto followed_s = wait_until(kSettleTimeoutS, [&] {
      return map.read() && levelling_error_deg(map.camera_to_map(), rolled_gravity) < 0.5;
    });
    check(followed_s.has_value(), "map follows a new IMU attitude",
          (followed_s ? "after " + num(*followed_s) + " s" : "not within " + num(kSettleTimeoutS) + " s") +
              ": levelling error " + num(levelling_error_deg(map.camera_to_map(), rolled_gravity)) +
              " deg (old attitude " + num(levelling_error_deg(map.camera_to_map(), expected_gravity_cam)) + " deg)");
    imu.set_orientation(imu_to_world);
    wait_until(kSettleTimeoutS,
               [&] { return map.read() && levelling_error_deg(map.camera_to_map(), expected_gravity_cam) < 0.5; });
  }

  // --- garbage on the bus ------------------------------------------------------------------
  {
    const auto before = ask_status(&why);
    map.read();
    const std::uint64_t sequence_before = map.header().map_sequence;
    constexpr int kWrongLengthBursts = 10;
    int send_errors = 0;
    const std::uint8_t payload[8] = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3, 4};
    for (int i = 0; i < kWrongLengthBursts; ++i) {
      // Known ids with the wrong length: the daemon's decoder must count them.
      send_errors += garbage.send_raw(xsens.quaternion_id, 7, payload) != 0;
      send_errors += garbage.send_raw(xsens.acceleration_id, 5, payload) != 0;
      send_errors += garbage.send_raw(xsens.status_word_id, 8, payload) != 0;
      // Foreign traffic the kernel filters must keep away from the daemon.
      send_errors += garbage.send_raw(0x123, 8, payload) != 0;
      send_errors += garbage.send_raw(xsens.quaternion_id | CAN_EFF_FLAG, 8, payload) != 0;
      send_errors += garbage.send_raw(xsens.quaternion_id | CAN_RTR_FLAG, 0, nullptr) != 0;
    }
    constexpr std::uint64_t kMalformedSent = 3 * kWrongLengthBursts;
    // Error frames as a failing controller would raise them (vcan passes
    // injected ones through, as vm_can_imu shows).
    const std::uint8_t controller[8] = {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0};
    send_errors += garbage.send_raw(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, controller) != 0;
    send_errors += garbage.send_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC, nullptr) != 0;
    constexpr std::uint64_t kErrorFramesSent = 2;
    check(send_errors == 0 && before.has_value(), "garbage sent",
          std::to_string(6 * kWrongLengthBursts + 2) + " frames, " + std::to_string(send_errors) + " send errors");

    std::optional<json> after;
    const auto counted_s = wait_until(kSettleTimeoutS, [&] {
      after = ask_status(&why);
      return after && before &&
             counter(*after, "can/malformed_frames") - counter(*before, "can/malformed_frames") >= kMalformedSent &&
             counter(*after, "can/error_frames") - counter(*before, "can/error_frames") >= kErrorFramesSent;
    });
    if (after && before) {
      const std::uint64_t malformed = counter(*after, "can/malformed_frames") - counter(*before, "can/malformed_frames");
      const std::uint64_t errors = counter(*after, "can/error_frames") - counter(*before, "can/error_frames");
      const std::uint64_t unknown = counter(*after, "can/unknown_id_frames") - counter(*before, "can/unknown_id_frames");
      const std::uint64_t dropped =
          counter(*after, "can/kernel_dropped_frames") - counter(*before, "can/kernel_dropped_frames");
      check(counted_s.has_value() && malformed == kMalformedSent && unknown == 0 && dropped == 0,
            "garbage counted", "malformed +" + num(malformed) + " of " + num(kMalformedSent) + ", unknown ids +" +
                                   num(unknown) + " (kernel-filtered), kernel drops +" + num(dropped));
      check(errors == kErrorFramesSent, "error frames counted",
            "error_frames +" + num(errors) + " of " + num(kErrorFramesSent) + ", by class " +
                at(*after, "can/error_frames_by_class").dump());
      check(counter(*after, "can/quaternion_frames") > counter(*before, "can/quaternion_frames") &&
                !flag(*after, "gravity/stale", true),
            "IMU still trusted amid garbage",
            "quaternion_frames " + num(counter(*before, "can/quaternion_frames")) + " -> " +
                num(counter(*after, "can/quaternion_frames")) + ", stale " + text(*after, "gravity/stale"));
    } else {
      check(false, "garbage counted", "no status: " + why);
    }
    // Up to 5 s for the next unflagged map (emulation on a busy host).
    for (const double until_s = now_s() + 5.0; now_s() < until_s;) {
      sleep_s(0.05);
      if (map.read() && map.header().map_sequence > sequence_before &&
          (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) == 0) {
        break;
      }
    }
    check(!died() && map.header().map_sequence > sequence_before &&
              (map.header().degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) == 0,
          "daemon keeps publishing after garbage",
          "map_sequence " + num(sequence_before) + " -> " + num(map.header().map_sequence) + ", degraded " +
              hex(map.header().degraded_bits));
    if (!daemon_alive) return abort_run();
  }

  // --- final status, for the log --------------------------------------------------------
  if (const auto reply = ask_status(&why)) {
    note("status frames " + at(*reply, "frames").dump());
    note("status latency " + at(*reply, "latency").dump());
    note("status degraded " + at(*reply, "degraded").dump());
  }

  // --- clean stop ---------------------------------------------------------------------------
  {
    ::kill(daemon, SIGTERM);
    const double term_s = now_s();
    std::optional<int> status_code;
    while (now_s() - term_s < 5.0 && !status_code) {
      status_code = reap(daemon);
      if (!status_code) sleep_s(0.005);
    }
    const double stop_s = now_s() - term_s;
    daemon_alive = !status_code.has_value();
    check(status_code && WIFEXITED(*status_code) && WEXITSTATUS(*status_code) == 0 && stop_s < 1.0,
          "SIGTERM: clean exit within 1 s",
          (status_code ? exit_text(*status_code) : std::string("still running")) + " after " + num(stop_s) + " s");
    if (daemon_alive) {
      ::kill(daemon, SIGKILL);
      ::waitpid(daemon, nullptr, 0);
    }
    const bool consistent = map.read();
    check(consistent && (map.header().degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0 &&
              map.header().map_sequence > 0,
          "final map marked WRITER_STOPPED",
          consistent ? describe(map.header()) : std::string("no consistent copy of the still-mapped segment"));
    const int fd = ::shm_open(kShmName, O_RDONLY, 0);
    const int open_errno = errno;
    if (fd >= 0) ::close(fd);
    check(fd < 0 && open_errno == ENOENT, "segment name unlinked",
          fd < 0 ? std::string("shm_open: ") + std::strerror(open_errno) : "segment still there");
  }
  imu.stop();
  dump_daemon_log();
  return finish(start_s);
}
