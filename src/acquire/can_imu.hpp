// Reading the Xsens MTi IMU from a Linux SocketCAN interface and keeping a
// gravity estimate up to date (the only Linux-specific part of the IMU path).
//
// Contract:
//  - CanImuReader opens a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to
//    one interface, with kernel filters for the configured Xsens ids (standard
//    data frames only), all error-frame classes enabled, kernel receive
//    timestamps and the kernel's drop counter. Any failure while opening
//    throws CanOpenError naming the interface, the step and errno (a kernel
//    without AF_CAN fails here, at start-up, not later).
//  - In steady state nothing throws: read errors, short reads, error frames
//    and malformed frames are counted and the last errno is kept.
//  - poll_once() waits at most timeout_ms, so a thread running run() stops
//    within one poll timeout of a stop request. Only one thread may poll;
//    status() and gravity() may be called from any thread.
//  - Receive times are the kernel's socket timestamps mapped onto
//    CLOCK_MONOTONIC (seconds); query with monotonic_now_s().
//  - Controller diagnostics (state, bus error counters) come from
//    libsocketcan over netlink; virtual interfaces have none and report
//    kUnavailable instead of failing.
#pragma once

#include <array>
#include <atomic>
#include <limits>
#include <cstdint>
#include <mutex>
#include <stop_token>
#include <string>
#include <system_error>

#include "acquire/xsens_can.hpp"
#include "core/triple_buffer.hpp"

namespace travd {

// The [can] table of the config file is this struct (src/config): interface
// is interface_name, imu_axes_in_camera is gravity.imu_to_camera_rotation, the
// other keys are the members of xsens and gravity by their names. The members
// below them (and xsens.sample_time_s_per_tick, gravity's world gravity and
// quaternion tolerance) are not config keys.
struct CanImuConfig {
  std::string interface_name = "can0";
  XsensCanConfig xsens;
  GravityEstimatorConfig gravity;
  int poll_timeout_ms = 100;
  // false: no id filter in the kernel, every frame reaches the decoder and
  // foreign ids are counted as unknown (bus survey / diagnostics).
  bool kernel_id_filters = true;
  // Frames handled per poll_once() at most, so a flooded bus cannot delay a
  // stop request indefinitely.
  int max_frames_per_poll = 256;
};

class CanOpenError : public std::system_error {
 public:
  CanOpenError(std::string interface_name, const std::string& step, int error_number);
  [[nodiscard]] const std::string& interface_name() const { return interface_name_; }
  [[nodiscard]] int error_number() const { return code().value(); }

 private:
  std::string interface_name_;
};

// Classes of SocketCAN error frames (bits of the error frame's id, linux/can/error.h).
enum class CanErrorClass : std::uint8_t {
  kTxTimeout,
  kLostArbitration,
  kController,
  kProtocol,
  kTransceiver,
  kNoAck,
  kBusOff,
  kBusError,
  kRestarted,
  kErrorCounter,
};
inline constexpr std::size_t kCanErrorClassCount = 10;
const char* to_string(CanErrorClass error_class);

struct CanErrorFrameCounters {
  std::uint64_t error_frames = 0;
  std::array<std::uint64_t, kCanErrorClassCount> by_class{};
  // TX/RX error counters from the newest error frame that carried them.
  bool have_error_counts = false;
  std::uint8_t last_tx_error_count = 0;
  std::uint8_t last_rx_error_count = 0;

  [[nodiscard]] std::uint64_t count(CanErrorClass error_class) const {
    return by_class[static_cast<std::size_t>(error_class)];
  }
};

// Adds one error frame (id including CAN_ERR_FLAG, 8 data bytes) to counters.
// Pure; split out so the classification is testable without a CAN kernel.
void count_can_error_frame(std::uint32_t can_id_with_flags, const std::array<std::uint8_t, 8>& data,
                           CanErrorFrameCounters& counters) noexcept;

// The frame the decoder sees for one SocketCAN data frame (struct can_frame:
// can_id with its EFF/RTR flags, len, data). Pure; split out, like
// count_can_error_frame, so what comes off the socket can be tested and
// fuzzed without a CAN kernel.
CanFrame to_can_frame(std::uint32_t can_id_with_flags, std::uint8_t length_bytes,
                      const std::array<std::uint8_t, 8>& data) noexcept;

struct CanSocketCounters {
  std::uint64_t frames_received = 0;        // data frames handed to the decoder
  std::uint64_t short_reads = 0;            // reads that were not one whole CAN frame
  std::uint64_t frames_timed_at_read = 0;   // no usable kernel timestamp: read time used
  std::uint64_t read_errors = 0;            // poll/recvmsg failures (other than "nothing queued")
  std::uint64_t kernel_dropped_frames = 0;  // socket queue overflows reported by the kernel
  int last_errno = 0;
};

enum class CanControllerState : std::uint8_t {
  kUnavailable,  // no CAN controller behind the interface (vcan), or the query failed
  kErrorActive,
  kErrorWarning,
  kErrorPassive,
  kBusOff,
  kStopped,
  kSleeping,
};
const char* to_string(CanControllerState state);

struct CanControllerDiagnostics {
  CanControllerState state = CanControllerState::kUnavailable;
  bool error_counters_available = false;
  std::uint16_t tx_error_count = 0;
  std::uint16_t rx_error_count = 0;
};

// Netlink query through libsocketcan; for diagnostics, not the frame path.
CanControllerDiagnostics query_can_controller(const std::string& interface_name) noexcept;

struct CanImuStatus {
  GravityEstimate gravity;
  XsensCanCounters decoder;
  GravityEstimatorCounters estimator;
  CanSocketCounters socket;
  CanErrorFrameCounters error_frames;
};

class CanImuReader {
 public:
  // Throws CanOpenError (socket, options, interface lookup, bind) or
  // InputError (unusable Xsens / gravity config, interface name).
  explicit CanImuReader(const CanImuConfig& config);
  ~CanImuReader();
  CanImuReader(const CanImuReader&) = delete;
  CanImuReader& operator=(const CanImuReader&) = delete;

  // Waits up to timeout_ms for traffic, then handles what is queued
  // (at most max_frames_per_poll). Returns the number of frames handled,
  // error frames included.
  int poll_once(int timeout_ms);
  int poll_once() { return poll_once(config_.poll_timeout_ms); }
  // Polls until stop is requested.
  void run(const std::stop_token& stop);

  [[nodiscard]] GravityEstimate gravity(double now_s) const;
  // The same estimate for the ONE real-time consumer thread (the daemon's
  // acquisition stage): no lock, no wait, no system call. The estimator state
  // is handed over through a triple buffer after every frame.
  [[nodiscard]] GravityEstimate gravity_lock_free(double now_s);
  // Receive time of the newest gravity-bearing frame (quaternion or
  // acceleration), -infinity before the first; any thread, one atomic load.
  [[nodiscard]] double last_gravity_message_s() const noexcept {
    return last_gravity_message_s_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] CanImuStatus status(double now_s) const;
  [[nodiscard]] CanControllerDiagnostics controller() const { return query_can_controller(config_.interface_name); }
  [[nodiscard]] const CanImuConfig& config() const { return config_; }

  // The clock receive times are expressed in.
  static double monotonic_now_s();

 private:
  enum class ReadOutcome { kFrame, kNothingQueued, kFailed };
  ReadOutcome read_one();

  CanImuConfig config_;
  int socket_fd_ = -1;
  mutable std::mutex mutex_;  // guards everything below
  XsensCanDecoder decoder_;
  GravityEstimator estimator_;
  TripleBuffer<GravityEstimator> published_estimator_;  // poller -> real-time consumer
  std::atomic<double> last_gravity_message_s_{-std::numeric_limits<double>::infinity()};
  CanSocketCounters socket_counters_;
  CanErrorFrameCounters error_counters_;
};

}  // namespace travd
