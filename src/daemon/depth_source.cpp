#include "daemon/depth_source.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/error.hpp"

namespace travd::daemon {
namespace {

// The recording's mean frame period (1/30 s for a single frame).
double mean_frame_period_s(const TumSequence& sequence) {
  if (sequence.size() < 2) return 1.0 / 30.0;
  const double span_s = sequence.frame(sequence.size() - 1).timestamp_s - sequence.frame(0).timestamp_s;
  return span_s / static_cast<double>(sequence.size() - 1);
}

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * 1e9)); }

// Absolute sleep on CLOCK_MONOTONIC: immune to the drift a chain of relative
// sleeps would accumulate over a long replay.
void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

const char* to_string(kinect::KinectState state) {
  switch (state) {
    case kinect::KinectState::kStopped: return "stopped";
    case kinect::KinectState::kConnecting: return "connecting";
    case kinect::KinectState::kStreaming: return "streaming";
    case kinect::KinectState::kDisconnected: return "disconnected";
  }
  return "?";
}

const char* to_string(kinect::KinectFault fault) {
  switch (fault) {
    case kinect::KinectFault::kNone: return "none";
    case kinect::KinectFault::kInitFailed: return "init_failed";
    case kinect::KinectFault::kOpenFailed: return "open_failed";
    case kinect::KinectFault::kStartFailed: return "start_failed";
    case kinect::KinectFault::kEventsFailed: return "events_failed";
    case kinect::KinectFault::kStalled: return "stalled";
  }
  return "?";
}

}  // namespace

// ------------------------------------------------------------ replay

ReplayDepthSource::ReplayDepthSource(const TravdConfig& config)
    : sequence_([&] {
        if (config.replay.sequence_dir.empty()) {
          throw InputError("replay.sequence_dir", "must name a TUM-layout sequence when daemon.source = \"replay\"");
        }
        return TumSequence::open(config.replay.sequence_dir, config.replay.max_time_difference_s);
      }()),
      realtime_(config.replay.pacing == ReplayPacing::kRealtime),
      loop_(config.replay.loop) {
  if (sequence_.size() == 0) throw InputError(sequence_.directory() + "/depth.txt", "lists no depth frames");
  error_.reserve(512);
  reported_bad_.assign(sequence_.size(), false);
  frame_period_s_ = mean_frame_period_s(sequence_);
  frame_period_ns_ = to_ns(frame_period_s_);
}

void ReplayDepthSource::start() { start_ns_ = monotonic_now_ns(); }

NextResult ReplayDepthSource::next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept {
  if (next_index_ >= sequence_.size()) {
    if (!loop_) {
      ended_.store(true, std::memory_order_relaxed);
      sleep_until_ns(monotonic_now_ns() + timeout.count());
      return NextResult::kEnded;
    }
    // The next pass starts one mean frame period after the last frame.
    const double span_s = sequence_.frame(sequence_.size() - 1).timestamp_s - sequence_.frame(0).timestamp_s;
    pass_offset_ns_ += to_ns(span_s + frame_period_s_);
    next_index_ = 0;
    passes_.fetch_add(1, std::memory_order_relaxed);
  }
  const TumFrame& frame = sequence_.frame(next_index_);
  const std::int64_t now_ns = monotonic_now_ns();
  std::int64_t due_ns = now_ns;
  if (realtime_) {
    due_ns = start_ns_ + pass_offset_ns_ + to_ns(frame.timestamp_s - sequence_.frame(0).timestamp_s);
    if (due_ns > now_ns + timeout.count()) {
      sleep_until_ns(now_ns + timeout.count());
      return NextResult::kNothing;
    }
    if (due_ns > now_ns) sleep_until_ns(due_ns);
  }
  const std::size_t index = next_index_++;
  try {
    sequence_.load_depth(index, slot.depth, scratch_);
  } catch (const std::exception& e) {
    // A bad recorded frame costs that frame only; a looping replay logs each
    // bad frame once and counts it on every pass.
    bad_frames_.fetch_add(1, std::memory_order_relaxed);
    if (reported_bad_[index]) return NextResult::kBadFrameAgain;
    reported_bad_[index] = true;
    error_.assign(sequence_.directory()).append("/depth.txt:").append(std::to_string(frame.depth_txt_line));
    error_.append(": frame skipped: ").append(e.what());
    return NextResult::kBadFrame;
  }
  // A live camera delivers the frame at its due time; decoding the PNG is
  // this source's own cost and counts into the latency.
  slot.capture_time_ns = realtime_ ? due_ns : monotonic_now_ns();
  slot.arrival_time_ns = slot.capture_time_ns;
  if (realtime_) {
    // Behind its schedule (images that decode slower than the recording's
    // rate): the frames still come, late; counted and shown, not stale.
    const std::int64_t behind_ns = monotonic_now_ns() - due_ns;
    behind_ns_.store(behind_ns, std::memory_order_relaxed);
    if (behind_ns > frame_period_ns_) late_frames_.fetch_add(1, std::memory_order_relaxed);
  }
  slot.gravity_cam = frame.gravity_cam;
  slot.ground_truth = frame.camera_to_world;
  frames_.fetch_add(1, std::memory_order_relaxed);
  return NextResult::kFrame;
}

nlohmann::json ReplayDepthSource::status() const {
  return {{"kind", "replay"},
          {"sequence_dir", sequence_.directory()},
          {"frames_in_sequence", sequence_.size()},
          {"pacing", realtime_ ? "realtime" : "fast"},
          {"loop", loop_},
          {"frames_read", frames_.load(std::memory_order_relaxed)},
          {"bad_frames", bad_frames_.load(std::memory_order_relaxed)},
          {"passes_completed", passes_.load(std::memory_order_relaxed)},
          {"late_frames", late_frames_.load(std::memory_order_relaxed)},
          {"behind_schedule_s", realtime_ ? static_cast<double>(behind_ns_.load(std::memory_order_relaxed)) * 1e-9 : 0.0},
          {"ended", ended_.load(std::memory_order_relaxed)}};
}

// ------------------------------------------------------------ kinect

KinectDepthSource::KinectDepthSource(const TravdConfig& config)
    // The depth table cuts at the normals' range so out-of-range depths never reach them.
    : source_(config.kinect, {config.normals.min_depth_m, config.normals.max_depth_m}) {
  source_.set_frame_listener(&KinectDepthSource::on_frame, this);
}

KinectDepthSource::~KinectDepthSource() { source_.stop(); }

void KinectDepthSource::on_frame(void* self) noexcept { static_cast<KinectDepthSource*>(self)->frame_ready_.ring(); }

void KinectDepthSource::start() { source_.start(); }
void KinectDepthSource::stop() { source_.stop(); }

NextResult KinectDepthSource::next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept {
  kinect::KinectFrame frame;
  if (!source_.try_pop(frame)) {
    frame_ready_.wait_for(timeout);
    if (!source_.try_pop(frame)) return NextResult::kNothing;
  }
  // One copy out of the driver's pool: the driver thread must get its slot
  // back at once, while the pipeline keeps this frame for several stages.
  std::copy(frame.depth->depth_m.begin(), frame.depth->depth_m.end(), slot.depth.depth_m.begin());
  slot.capture_time_ns = to_ns(frame.receive_time_s);
  slot.arrival_time_ns = slot.capture_time_ns;
  // The accelerometer reads specific force (+g up at rest); gravity is its opposite.
  if (frame.accel_valid) {
    slot.gravity_cam = kinect::gravity_cam_from_accel(source_.config().accel_axes_in_camera, frame.accel_mps2);
  } else {
    slot.gravity_cam.reset();
  }
  slot.ground_truth.reset();
  source_.release(frame);
  return NextResult::kFrame;
}

bool KinectDepthSource::streaming() const noexcept {
  return source_.status().state == kinect::KinectState::kStreaming;
}

nlohmann::json KinectDepthSource::status() const {
  const kinect::KinectStatus s = source_.status();
  return {{"kind", "kinect"},
          {"state", to_string(s.state)},
          {"last_fault", to_string(s.last_fault)},
          {"connect_attempts", s.connect_attempts},
          {"connect_failures", s.connect_failures},
          {"connection_losses", s.connection_losses},
          {"frames_received", s.frames_received},
          {"frames_dropped_in_driver", s.frames_dropped},
          {"backoff_s", s.backoff_s}};
}

std::unique_ptr<DepthSource> make_depth_source(const TravdConfig& config) {
  if (config.daemon.source == DepthSourceKind::kKinect) return std::make_unique<KinectDepthSource>(config);
  return std::make_unique<ReplayDepthSource>(config);
}

}  // namespace travd::daemon
