// Odometry datagrams against the whole daemon (issue 11, finding 3): a
// datagram with a valid CRC and an absurd position (1e300 m) is refused,
// counted in the status document beside every other verdict of the
// receiver, and the map says why it stopped following the base
// (pose_unreliable, reason odometry_implausible) while its window stays at
// the last plausible pose.
//
// Deterministic on a loaded machine: a thread plays the robot base, sending
// a datagram stamped with the current time every 20 ms (a plausible pose or
// an absurd one, as the test says), and the test waits for what the daemon
// shows (status, shm), bounded; no fixed sleeps decide anything.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <string>

#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"
#include "pose/odometry_datagram.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

namespace {

std::int64_t monotonic_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

// A port nobody uses right now (the kernel's pick, then released).
std::uint16_t free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  socklen_t size = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size);
  ::close(fd);
  return ntohs(address.sin_port);
}

class OdometrySender {
 public:
  explicit OdometrySender(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~OdometrySender() { ::close(fd_); }
  OdometrySender(const OdometrySender&) = delete;
  OdometrySender& operator=(const OdometrySender&) = delete;
  // One datagram with a valid CRC, stamped now.
  void send(const Eigen::Vector3d& position_m) {
    travd::pose::OdometryMessage m;
    m.sequence = ++sequence_;
    m.timestamp_ns = static_cast<std::uint64_t>(monotonic_ns());
    m.position_m = position_m;
    std::array<std::uint8_t, travd::pose::kOdometryDatagramBytes> bytes{};
    travd::pose::encode_odometry(m, bytes);
    (void)::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }

 private:
  int fd_ = -1;
  sockaddr_in to_{};
  std::uint32_t sequence_ = 0;
};

}  // namespace

TEST_CASE("travd run: odometry at 1e300 m is refused, counted in status, and the map flagged", "[daemon]") {
  const std::string test = "odometry_gate";
  ScratchDir scratch;
  const std::string sequence = scratch.file("seq");
  make_lab_sequence(scratch, sequence, 20);
  ShmNameGuard shm(unique_shm_name());
  DaemonTestConfig config;
  config.sequence_dir = sequence;
  config.loop = true;
  config.pose_source = "udp";
  config.pose_udp_port = free_udp_port();
  config.shm_name = shm.name();
  config.status_socket = scratch.file("status.sock");
  const std::string config_path = scratch.file("travd.toml");
  write_text_file(config_path, config.to_toml());
  NotifySink notify(shm.name());
  // The base: it must be sending before the daemon can fuse (and so publish) a first map.
  std::atomic<bool> absurd{false}, done{false};
  const Eigen::Vector3d home(1.0, 2.0, 0.0);
  std::thread base([&] {
    OdometrySender sender(config.pose_udp_port);
    while (!done.load()) {
      sender.send(absurd.load() ? Eigen::Vector3d(1e300, 0.0, 0.0) : home);
      std::this_thread::sleep_for(20ms);
    }
  });
  struct Join {
    std::atomic<bool>& done;
    std::thread& thread;
    ~Join() {
      done.store(true);
      thread.join();
    }
  } join{done, base};
  ChildProcess daemon(daemon_argv(config_path), daemon_environment(&notify, 0), scratch.file("travd.out"),
                      scratch.file("travd.err"));
  PrintFilesAtExit logs({scratch.file("travd.err")});
  REQUIRE(wait_for_ready(notify, daemon, 60000ms).has_value());
  ShmView view(shm.name());
  REQUIRE(view.valid());

  // Polls the status document until satisfied(document), bounded.
  const auto status_until = [&](auto satisfied) -> std::optional<nlohmann::json> {
    const auto deadline = Clock::now() + 30s;
    while (Clock::now() < deadline) {
      std::string error;
      if (auto status = status_request(config.status_socket, R"({"cmd":"status"})", error);
          status && satisfied(*status)) {
        return status;
      }
      std::this_thread::sleep_for(20ms);
    }
    return std::nullopt;
  };
  auto status = status_until([](const nlohmann::json& s) { return s["pose"]["good"].get<std::uint64_t>() > 0; });
  REQUIRE(status.has_value());

  // Absurd positions, CRC and all: refused, counted, the frames flagged.
  absurd.store(true);
  status = status_until([](const nlohmann::json& s) {
    const nlohmann::json& reasons = s["pose"]["reasons"];
    return s["pose"]["odometry"]["implausible_position"].get<std::uint64_t>() >= 10 &&
           reasons.contains("odometry_implausible") && reasons["odometry_implausible"].get<std::uint64_t>() >= 3;
  });
  REQUIRE(status.has_value());
  const nlohmann::json& odometry = (*status)["pose"]["odometry"];
  INFO(odometry.dump());
  // Every verdict the receiver counts is in the document.
  for (const char* key : {"datagrams", "accepted", "bad_magic", "bad_version", "bad_header_size", "bad_flags",
                          "bad_value", "bad_timestamp", "bad_quaternion", "sequence_gaps", "receive_errors",
                          "kernel_drops", "crc_failures", "bad_length", "out_of_order", "duplicates",
                          "implausible_position", "implausible_motion", "refusing"}) {
    CHECK(odometry.contains(key));
  }
  CHECK(odometry["refusing"] == true);
  CHECK(odometry["sequence_gaps"] == 0);
  // The map follows no absurd pose: still flagged, still at the last plausible one.
  const auto flagged_deadline = Clock::now() + 30s;
  const travd_shm_header* h = nullptr;
  while (Clock::now() < flagged_deadline) {
    h = view.read();
    if (h != nullptr && (h->degraded_bits & TRAVD_SHM_DEGRADED_POSE_UNRELIABLE) != 0 &&
        h->capture_time_ns > static_cast<std::uint64_t>(monotonic_ns()) - 500'000'000ULL) {
      break;
    }
    h = nullptr;
    std::this_thread::sleep_for(20ms);
  }
  REQUIRE(h != nullptr);
  CHECK(std::isfinite(h->robot_x_m));
  CHECK(std::abs(h->robot_x_m) < 10.0);
  CHECK((h->degraded_bits & TRAVD_SHM_DEGRADED_WINDOW_HELD) == 0);  // the gate stopped it before the window
  CHECK(std::string(read_text_file(scratch.file("travd.err"))).find("cannot place the map window") ==
        std::string::npos);

  // Plausible odometry again: no longer refusing.
  absurd.store(false);
  status = status_until([](const nlohmann::json& s) { return s["pose"]["odometry"]["refusing"] == false; });
  REQUIRE(status.has_value());
  report_figure(test, "odometry " + (*status)["pose"]["odometry"].dump());
  (void)stop_cleanly(daemon, SIGTERM, "SIGTERM", test);
}
