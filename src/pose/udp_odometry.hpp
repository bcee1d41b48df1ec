// Receiver of the robot base's odometry datagrams (include/travd/travd_odom.h).
//
// Purpose: listen on a UDP port, validate every datagram, put each accepted
// pose on travd's CLOCK_MONOTONIC time line and into a PoseHistory, from
// which the pipeline interpolates poses to its frame times.
//
// Contract:
// - The constructor binds the socket (numeric IPv4/IPv6 host only, no DNS;
//   port 0 = any free port, see bound_port()); any failure throws InputError
//   whose what() starts with "host:port: ". Nothing else throws after that,
//   except start() when the thread cannot be created (std::system_error).
// - start() runs a receiver thread (non-real-time, named "travd-odom");
//   stop() (also run by the destructor) returns within 100 ms: the thread
//   waits in poll() on the socket and an eventfd that stop() signals.
// - The receiver thread is the history's only writer; the pipeline reads the
//   history concurrently (PoseHistory is a single-writer seqlock).
// - Every datagram is counted once: accepted, or rejected by the first
//   reason found (OdometryReceiverCounters); counters() is lock-free and may
//   be called from any thread.
// - CLOCK_REALTIME stamps (TRAVD_ODOM_FLAG_REALTIME) are moved to
//   CLOCK_MONOTONIC with the offset between the clocks sampled at receipt, so
//   an NTP step after the measurement shifts that sample (and only that one).
// - A stamp further than max_receipt_skew_s from the receipt time is refused
//   (kBadTimestamp): it almost always means a sender on another host stamped
//   with its own CLOCK_MONOTONIC, which would otherwise make every frame look
//   "too old" or "too new" without saying why.
// - Plausibility: a datagram that passed every wire check (a valid CRC) is
//   still refused when a position coordinate is beyond max_position_m, or
//   when it moves the base from the newest accepted sample faster than
//   max_odometry_speed_mps (plus kPlausibilitySlack_m) or turns it faster
//   than max_odometry_turn_rate_deg_s (plus kPlausibilitySlack_deg): counted
//   as implausible_position / implausible_motion and never inserted. Until a
//   plausible datagram is accepted again, refusing() is true and the pose
//   source flags its frames "odometry_implausible". The motion test is
//   against the newest *accepted* sample, so a real relocalisation of the
//   base's odometry is taken once the time since then makes the move
//   possible at the speed limit.
// - Kernel drops (socket buffer overflows under a flood) are read from
//   SO_RXQ_OVFL on every datagram: counters().kernel_drops.
#pragma once

#include <atomic>
#include <span>
#include <cstdint>
#include <string>
#include <thread>

#include "pose/odometry_datagram.hpp"
#include "pose/pose_history.hpp"

namespace travd::pose {

struct UdpOdometryConfig {
  std::string listen_host = "127.0.0.1";  // numeric; "0.0.0.0" / "::" for every interface
  std::uint16_t port = TRAVD_ODOM_DEFAULT_PORT;
  double max_receipt_skew_s = 1.0;
  // Plausibility gate ([pose] max_position_m, max_odometry_speed_mps,
  // max_odometry_turn_rate_deg_s): finite and > 0.
  double max_position_m = 10000.0;
  double max_odometry_speed_mps = 5.0;
  double max_odometry_turn_rate_deg_s = 360.0;
};

// What the motion test allows beyond speed x time: a sender's quantisation
// and timestamp jitter must not refuse a base that stands or creeps.
inline constexpr double kPlausibilitySlack_m = 0.05;
inline constexpr double kPlausibilitySlack_deg = 2.0;

struct OdometryReceiverCounters {
  std::uint64_t datagrams = 0;  // every datagram read from the socket
  std::uint64_t accepted = 0;   // inserted into the history
  std::uint64_t bad_length = 0, bad_magic = 0, bad_version = 0, bad_header_size = 0, crc_failures = 0,
                bad_flags = 0, bad_value = 0, bad_timestamp = 0, bad_quaternion = 0;
  std::uint64_t out_of_order = 0;  // stamp older than the newest accepted one
  std::uint64_t duplicates = 0;    // stamp equal to the newest accepted one
  std::uint64_t sequence_gaps = 0;  // datagrams the sequence numbers say were lost
  std::uint64_t realtime_stamped = 0;  // accepted with TRAVD_ODOM_FLAG_REALTIME
  std::uint64_t receive_errors = 0;    // recv() failures other than "nothing to read"
  std::uint64_t implausible_position = 0;  // a coordinate beyond max_position_m
  std::uint64_t implausible_motion = 0;    // faster than max_odometry_speed_mps / _turn_rate_deg_s
  std::uint64_t kernel_drops = 0;          // datagrams the kernel dropped (SO_RXQ_OVFL)
  bool refusing = false;                   // the newest verdict was implausible
  int last_errno = 0;
  // CLOCK_MONOTONIC of the newest accepted measurement, ns (0 = none yet).
  std::uint64_t newest_measurement_ns = 0;

  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return bad_length + bad_magic + bad_version + bad_header_size + crc_failures + bad_flags + bad_value +
           bad_timestamp + bad_quaternion + out_of_order + duplicates + implausible_position + implausible_motion;
  }
};

class UdpOdometryReceiver {
 public:
  UdpOdometryReceiver(const UdpOdometryConfig& config, PoseHistory& history);
  ~UdpOdometryReceiver();
  UdpOdometryReceiver(const UdpOdometryReceiver&) = delete;
  UdpOdometryReceiver& operator=(const UdpOdometryReceiver&) = delete;

  void start();
  void stop() noexcept;

  [[nodiscard]] OdometryReceiverCounters counters() const noexcept;
  // True from an implausible datagram until the next accepted one (any thread).
  [[nodiscard]] bool refusing() const noexcept { return refusing_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint16_t bound_port() const noexcept { return bound_port_; }
  // "host:port" as given, for messages and the status document.
  [[nodiscard]] const std::string& endpoint() const noexcept { return endpoint_; }

  // One datagram as the thread handles it, with the receipt clocks given;
  // public so tests can drive the validation without a socket or a thread.
  // Call only while the thread is not running (it is the history's writer).
  void handle_datagram(std::span<const std::uint8_t> bytes, std::int64_t receipt_monotonic_ns,
                       std::int64_t receipt_realtime_ns) noexcept;

 private:
  void run() noexcept;
  // The counter a datagram's verdict goes to (inserting it when accepted).
  std::atomic<std::uint64_t>& classify(std::span<const std::uint8_t> bytes, std::int64_t receipt_monotonic_ns,
                                       std::int64_t receipt_realtime_ns) noexcept;
  // The implausible_* counter a decoded sample goes to, or nullptr when plausible.
  std::atomic<std::uint64_t>* check_plausible(const BasePose& sample) noexcept;
  void note_sequence(std::uint32_t sequence) noexcept;
  void drain() noexcept;
  void count(std::atomic<std::uint64_t>& counter) noexcept { counter.fetch_add(1, std::memory_order_relaxed); }

  PoseHistory& history_;
  std::string endpoint_;
  std::int64_t max_receipt_skew_ns_ = 0;
  double max_position_m_ = 0.0;
  double max_speed_mps_ = 0.0;
  double max_turn_rate_rad_s_ = 0.0;
  int socket_fd_ = -1;
  int wake_fd_ = -1;
  std::uint16_t bound_port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_requested_{false};

  bool have_sequence_ = false;  // receiver-thread only
  std::uint32_t last_sequence_ = 0;
  bool have_accepted_ = false;  // receiver-thread only: the motion test's reference
  BasePose last_accepted_;

  std::atomic<std::uint64_t> datagrams_{0}, accepted_{0}, bad_length_{0}, bad_magic_{0}, bad_version_{0},
      bad_header_size_{0}, crc_failures_{0}, bad_flags_{0}, bad_value_{0}, bad_timestamp_{0}, bad_quaternion_{0},
      out_of_order_{0}, duplicates_{0}, sequence_gaps_{0}, realtime_stamped_{0}, receive_errors_{0},
      implausible_position_{0}, implausible_motion_{0}, kernel_drops_{0}, newest_measurement_ns_{0};
  std::atomic<bool> refusing_{false};
  std::atomic<int> last_errno_{0};
};

}  // namespace travd::pose
