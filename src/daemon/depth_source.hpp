// Where the daemon's depth frames come from: a live Kinect (libfreenect) or a
// recorded TUM-layout sequence replayed in real time or as fast as possible.
//
// Contract:
//  - The constructor and start() do everything that can fail at start-up
//    (open the sequence, validate a fakenect dump, ...) and throw InputError
//    naming the file, line or key. After start() nothing throws.
//  - next() is called by the acquisition thread only. It waits at most
//    `timeout` for the next frame and fills the slot's depth image, capture
//    and arrival times (CLOCK_MONOTONIC ns), the gravity the source itself
//    measured (a replay's accelerometer.txt, the Kinect's accelerometer) and
//    the ground-truth pose if the source has one. It does not allocate for a
//    live Kinect; a replay decodes PNGs through libpng, which allocates per
//    file (replay is an offline and demo source).
//  - A bad recorded frame (unreadable PNG, wrong size) is skipped: next()
//    returns kBadFrame and error() names the file; the sequence goes on.
//  - status() may be called from any thread (atomics only).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "acquire/tum_sequence.hpp"
#include "config/config.hpp"
#include "core/types.hpp"
#include "daemon/frame_pool.hpp"
#include "io/png.hpp"
#include "kinect/kinect_source.hpp"
#include "rt/doorbell.hpp"
#include "rt/monotonic_clock.hpp"

namespace travd::daemon {

enum class NextResult : std::uint8_t {
  kFrame,     // the slot holds a new frame
  kNothing,   // no frame within the timeout (or the camera is away)
  kEnded,     // a replay without loop reached its end: no more frames will come
  kBadFrame,  // a recorded frame could not be read; error() says why
  kBadFrameAgain,  // a recorded frame that failed on an earlier loop pass again: count it, it was logged then
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  [[nodiscard]] virtual Intrinsics intrinsics() const = 0;
  virtual void start() = 0;
  virtual void stop() = 0;
  virtual NextResult next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept = 0;
  // The last bad frame's message (acquisition thread; valid until the next next()).
  [[nodiscard]] virtual const char* error() const noexcept { return ""; }
  // True while frames are expected to arrive (camera streaming, replay running).
  [[nodiscard]] virtual bool streaming() const noexcept = 0;
  // Diagnostics for the status socket (housekeeping thread).
  [[nodiscard]] virtual nlohmann::json status() const = 0;
  [[nodiscard]] virtual const char* name() const noexcept = 0;
};

using rt::monotonic_now_ns;

class ReplayDepthSource final : public DepthSource {
 public:
  // Throws InputError for an unusable sequence (naming the file and line).
  explicit ReplayDepthSource(const TravdConfig& config);

  [[nodiscard]] Intrinsics intrinsics() const override { return sequence_.intrinsics(); }
  void start() override;
  void stop() override {}
  NextResult next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept override;
  [[nodiscard]] const char* error() const noexcept override { return error_.c_str(); }
  [[nodiscard]] bool streaming() const noexcept override { return !ended_.load(std::memory_order_relaxed); }
  [[nodiscard]] nlohmann::json status() const override;
  [[nodiscard]] const char* name() const noexcept override { return "replay"; }
  [[nodiscard]] const TumSequence& sequence() const { return sequence_; }

 private:
  double frame_period_s_ = 0.0;  // the recording's mean, fixed at construction
  std::int64_t frame_period_ns_ = 0;
  TumSequence sequence_;
  bool realtime_;
  bool loop_;
  TumSequence::LoadScratch scratch_;
  std::string error_;
  std::vector<bool> reported_bad_;  // per frame: its failure was logged
  std::size_t next_index_ = 0;
  std::int64_t start_ns_ = 0;        // monotonic time of frame 0 of the current pass
  std::int64_t pass_offset_ns_ = 0;  // added per loop pass
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> bad_frames_{0};
  std::atomic<std::uint64_t> passes_{0};
  std::atomic<std::uint64_t> late_frames_{0};  // delivered over a frame period behind their due time
  std::atomic<std::int64_t> behind_ns_{0};     // the latest frame's delay behind its due time
  std::atomic<bool> ended_{false};
};

class KinectDepthSource final : public DepthSource {
 public:
  // Throws InputError for an unusable [kinect] config (naming the key).
  explicit KinectDepthSource(const TravdConfig& config);
  ~KinectDepthSource() override;

  [[nodiscard]] Intrinsics intrinsics() const override { return source_.intrinsics(); }
  void start() override;  // fakenect: validates FAKENECT_PATH first (InputError)
  void stop() override;
  NextResult next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept override;
  [[nodiscard]] bool streaming() const noexcept override;
  [[nodiscard]] nlohmann::json status() const override;
  [[nodiscard]] const char* name() const noexcept override { return "kinect"; }

 private:
  static void on_frame(void* self) noexcept;

  kinect::KinectSource source_;
  rt::Doorbell frame_ready_;
};

std::unique_ptr<DepthSource> make_depth_source(const TravdConfig& config);

}  // namespace travd::daemon
