// Timestamped robot-base poses and their interpolation to frame times.
//
// Purpose: odometry arrives at its own rate and with its own jitter; each
// depth frame needs the base pose at the frame's capture time. PoseHistory
// keeps the recent samples and answers "where was the base at time t".
//
// Contract:
// - Fixed capacity, sized in the constructor; insert() and lookup() never
//   allocate, never block and never throw.
// - insert(): sample times must strictly increase; an older or equal time, a
//   non-finite value or a zero quaternion is refused and counted. The oldest
//   sample is overwritten once the ring is full. Quaternions are normalised.
// - lookup(t): between two samples whose gap <= max_interpolation_gap_s the
//   pose is interpolated (position linearly, orientation by slerp). Newer
//   than the newest sample by at most max_extrapolation_s it is extrapolated
//   (held, or continued from the last two samples). Anything else gives no
//   trustworthy pose; the result says why and still carries the nearest
//   sample, so a caller may hold it while flagging the pose as unreliable.
// - A non-finite lookup time gives PoseFit::kEmpty.
// - Threads: ONE thread may insert() while any number of threads lookup() or
//   read counters(). lookup() is lock-free (a seqlock: it retries while an
//   insert is in progress and gives up with PoseFit::kContended after a
//   bounded number of attempts instead of spinning forever).
// - No clock, sockets or threads inside: times are whatever the caller uses
//   (the daemon: CLOCK_MONOTONIC seconds).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace travd::pose {

// Base frame (x forward, y left, z up) in the odometry frame at time_s.
struct BasePose {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // base -> odometry
};

enum class ExtrapolationMode : std::uint8_t {
  kHold,    // keep the newest pose (a base that stops often stops hard)
  kLinear,  // continue the motion between the last two samples
};

struct PoseHistoryConfig {
  std::size_t capacity = 256;  // samples kept; >= 2 (2.5 s at 100 Hz)
  double max_interpolation_gap_s = 0.2;
  double max_extrapolation_s = 0.1;
  ExtrapolationMode extrapolation = ExtrapolationMode::kLinear;
};

enum class PoseFit : std::uint8_t {
  kInterpolated,  // between two close samples (or exactly on one)
  kExtrapolated,  // shortly after the newest sample
  kEmpty,         // no sample yet: no pose at all
  kTooOld,        // before the oldest sample kept (pose = oldest sample)
  kTooNew,        // too long after the newest sample (pose = newest sample)
  kGapTooLarge,   // the bracketing samples are too far apart (pose = nearer one)
  kContended,     // inserts kept interrupting the read (pose = identity)
};
[[nodiscard]] const char* to_string(PoseFit fit) noexcept;

struct PoseLookup {
  PoseFit fit = PoseFit::kEmpty;
  BasePose pose;  // time_s = the requested time when interpolated/extrapolated
  // The pose may be used as is (otherwise it is only a best guess).
  [[nodiscard]] bool trustworthy() const noexcept {
    return fit == PoseFit::kInterpolated || fit == PoseFit::kExtrapolated;
  }
  // A best guess exists (any sample was available).
  [[nodiscard]] bool has_pose() const noexcept { return fit != PoseFit::kEmpty && fit != PoseFit::kContended; }
};

enum class InsertResult : std::uint8_t { kAccepted, kOutOfOrder, kDuplicate, kInvalid };

struct PoseHistoryCounters {
  std::uint64_t inserted = 0;
  std::uint64_t out_of_order = 0;  // time older than the newest sample
  std::uint64_t duplicates = 0;    // time equal to the newest sample
  std::uint64_t invalid = 0;       // non-finite time/position/orientation or zero quaternion
  std::uint64_t lookup_retries = 0;     // reads repeated because an insert overlapped
  std::uint64_t lookups_contended = 0;  // reads that gave up (PoseFit::kContended)
};

// The pose at time_s on the constant-velocity path through a and b
// (a.time_s < b.time_s): between them an interpolation (linear position,
// slerp orientation), after b an extrapolation along the same path.
[[nodiscard]] BasePose blend(const BasePose& a, const BasePose& b, double time_s) noexcept;

class PoseHistory {
 public:
  // capacity >= 2, gaps finite and >= 0; std::invalid_argument otherwise.
  explicit PoseHistory(const PoseHistoryConfig& config);

  PoseHistory(const PoseHistory&) = delete;
  PoseHistory& operator=(const PoseHistory&) = delete;

  // Single writer thread only.
  InsertResult insert(const BasePose& sample) noexcept;
  // Any thread.
  [[nodiscard]] PoseLookup lookup(double time_s) const noexcept;
  [[nodiscard]] PoseHistoryCounters counters() const noexcept;
  [[nodiscard]] std::size_t size() const noexcept;
  [[nodiscard]] const PoseHistoryConfig& config() const noexcept { return config_; }

 private:
  // Every word atomic so a reader overlapping an insert reads stale or new
  // values but never has a data race; the sequence number tells it to retry.
  struct Slot {
    std::atomic<double> time_s{0.0};
    std::atomic<double> px{0.0}, py{0.0}, pz{0.0};
    std::atomic<double> qw{1.0}, qx{0.0}, qy{0.0}, qz{0.0};
  };
  [[nodiscard]] BasePose load(std::uint64_t logical_index) const noexcept;
  [[nodiscard]] double load_time(std::uint64_t logical_index) const noexcept;
  [[nodiscard]] PoseLookup resolve(double time_s, std::uint64_t written) const noexcept;

  PoseHistoryConfig config_;
  std::unique_ptr<Slot[]> slots_;
  // Odd while an insert is writing; readers retry when it changed under them.
  std::atomic<std::uint64_t> sequence_{0};
  std::atomic<std::uint64_t> written_{0};  // samples ever inserted; slot = index % capacity
  double newest_time_s_ = 0.0;             // writer-only copy, so insert() reads no atomics
  std::atomic<std::uint64_t> inserted_{0}, out_of_order_{0}, duplicates_{0}, invalid_{0};
  mutable std::atomic<std::uint64_t> lookup_retries_{0}, lookups_contended_{0};
};

}  // namespace travd::pose
