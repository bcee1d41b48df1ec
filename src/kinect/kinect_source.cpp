#include "kinect/kinect_source.hpp"

#include <libfreenect.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "kinect/fakenect_dump.hpp"
#include "kinect/kinect_depth.hpp"

namespace travd::kinect {
namespace {

constexpr double kStandardGravityMps2 = 9.80665;
constexpr std::size_t kPixelCount =
    static_cast<std::size_t>(KinectSource::kWidthPx) * static_cast<std::size_t>(KinectSource::kHeightPx);

double steady_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Slot indices passed one way between exactly one producer and one consumer.
class SpscIndexRing {
 public:
  explicit SpscIndexRing(std::size_t capacity) : slots_(capacity + 1) {}

  bool push(int value) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = (head + 1) % slots_.size();
    if (next == tail_.load(std::memory_order_acquire)) return false;
    slots_[head] = value;
    head_.store(next, std::memory_order_release);
    return true;
  }
  bool pop(int& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    value = slots_[tail];
    tail_.store((tail + 1) % slots_.size(), std::memory_order_release);
    return true;
  }

 private:
  std::vector<int> slots_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }

void check_config(const KinectSourceConfig& c, const DepthRange& range) {
  if (c.device_index < 0) throw std::invalid_argument("KinectSourceConfig: device_index must be >= 0");
  if (!(range.min_m >= 0.0) || !(range.min_m < range.max_m) || !std::isfinite(range.max_m)) {
    throw std::invalid_argument("KinectSource: need a depth range 0 <= min_m < max_m (finite)");
  }
  if (!positive_finite(c.initial_backoff_s) || !positive_finite(c.max_backoff_s) ||
      c.initial_backoff_s > c.max_backoff_s) {
    throw std::invalid_argument("KinectSourceConfig: need 0 < initial_backoff_s <= max_backoff_s (finite)");
  }
  if (!positive_finite(c.events_timeout_s) || !positive_finite(c.stall_timeout_s) ||
      !positive_finite(c.accel_period_s)) {
    throw std::invalid_argument(
        "KinectSourceConfig: events_timeout_s, stall_timeout_s, accel_period_s must be positive and finite");
  }
  if (c.pool_size < 2) throw std::invalid_argument("KinectSourceConfig: pool_size must be >= 2");
}

}  // namespace

struct KinectSource::Impl {
  struct Slot {
    DepthImage depth;
    KinectFrame frame;
  };

  Impl(const KinectSourceConfig& c, const DepthRange& range)
      : config(c),
        table(make_depth_table(range.min_m, range.max_m)),
        slots(static_cast<std::size_t>(c.pool_size)),
        raw_buffer(kPixelCount, 0),
        free_slots(static_cast<std::size_t>(c.pool_size)),
        ready_slots(static_cast<std::size_t>(c.pool_size)) {
    for (int i = 0; i < c.pool_size; ++i) {
      Slot& slot = slots[static_cast<std::size_t>(i)];
      slot.depth.resize(kWidthPx, kHeightPx);
      slot.frame.depth = &slot.depth;
      slot.frame.slot = i;
      free_slots.push(i);
    }
    backoff_s = c.initial_backoff_s;
    published_backoff_s.store(backoff_s, std::memory_order_relaxed);
  }

  // ---- acquisition thread only ----

  static void depth_callback(freenect_device* device, void* raw, std::uint32_t timestamp) {
    static_cast<Impl*>(freenect_get_user(device))->on_depth(static_cast<const std::uint16_t*>(raw), timestamp);
  }

  void on_depth(const std::uint16_t* raw, std::uint32_t timestamp) {
    const double now_s = steady_now_s();
    last_frame_time_s = now_s;
    ++frames_this_connection;
    const std::uint64_t sequence = frames_received.fetch_add(1, std::memory_order_relaxed);
    int index = -1;
    if (!free_slots.pop(index)) {
      frames_dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    Slot& slot = slots[static_cast<std::size_t>(index)];
    float* out = slot.depth.depth_m.data();
    for (std::size_t i = 0; i < kPixelCount; ++i) out[i] = lookup_depth_m(table, raw[i]);
    read_accel();
    slot.frame.sequence = sequence;
    slot.frame.device_timestamp = timestamp;
    slot.frame.receive_time_s = now_s;
    slot.frame.accel_mps2 = accel_mps2;
    slot.frame.accel_valid = accel_valid;
    ready_slots.push(index);  // cannot be full: it never holds more than the pool
    if (frame_listener != nullptr) frame_listener(frame_listener_context);
  }

  // The driver's cached tilt state: refreshed by freenect_update_tilt_state on
  // hardware, by 'a' records under fakenect (whose update is a no-op).
  void read_accel() {
    freenect_raw_tilt_state* tilt = freenect_get_tilt_state(device);
    if (tilt == nullptr || !tilt_update_ok) {
      accel_valid = false;
      return;
    }
    double x = 0.0, y = 0.0, z = 0.0;
    freenect_get_mks_accel(tilt, &x, &y, &z);
    accel_mps2 = Eigen::Vector3d(x, y, z);
    const double magnitude_mps2 = accel_mps2.norm();
    accel_valid = magnitude_mps2 >= 0.5 * kStandardGravityMps2 && magnitude_mps2 <= 1.5 * kStandardGravityMps2;
  }

  KinectFault connect() {
    if (freenect_init(&context, nullptr) < 0) {
      context = nullptr;
      return KinectFault::kInitFailed;
    }
    // Failures are reported through status(); the driver's own log would
    // repeat them at every back-off.
    freenect_set_log_level(context, FREENECT_LOG_FATAL);
    freenect_select_subdevices(context,
                               static_cast<freenect_device_flags>(FREENECT_DEVICE_MOTOR | FREENECT_DEVICE_CAMERA));
    // fakenect succeeds with a NULL device, so only the return code counts.
    if (freenect_open_device(context, &device, config.device_index) < 0) return KinectFault::kOpenFailed;
    device_open = true;
    const freenect_frame_mode mode = freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT);
    if (!mode.is_valid || mode.width != kWidthPx || mode.height != kHeightPx ||
        static_cast<std::size_t>(mode.bytes) != kPixelCount * sizeof(std::uint16_t) ||
        freenect_set_depth_mode(device, mode) < 0 || freenect_set_depth_buffer(device, raw_buffer.data()) < 0) {
      return KinectFault::kStartFailed;
    }
    freenect_set_user(device, this);
    freenect_set_depth_callback(device, &Impl::depth_callback);
    if (freenect_start_depth(device) < 0) return KinectFault::kStartFailed;
    depth_started = true;
    return KinectFault::kNone;
  }

  void disconnect() {
    if (depth_started) freenect_stop_depth(device);
    if (device_open) freenect_close_device(device);
    if (context != nullptr) freenect_shutdown(context);
    depth_started = false;
    device_open = false;
    device = nullptr;
    context = nullptr;
    tilt_update_ok = false;
    accel_valid = false;
  }

  KinectFault stream() {
    state.store(KinectState::kStreaming, std::memory_order_relaxed);
    frames_this_connection = 0;
    last_frame_time_s = steady_now_s();
    double next_accel_s = 0.0;
    const double timeout_whole_s = std::floor(config.events_timeout_s);
    timeval timeout{};
    timeout.tv_sec = static_cast<time_t>(timeout_whole_s);
    timeout.tv_usec = static_cast<suseconds_t>((config.events_timeout_s - timeout_whole_s) * 1e6);
    while (!stop_requested.load(std::memory_order_relaxed)) {
      const double now_s = steady_now_s();
      if (now_s >= next_accel_s) {
        tilt_update_ok = freenect_update_tilt_state(device) >= 0;
        next_accel_s = now_s + config.accel_period_s;
      }
      timeval wait = timeout;  // libfreenect may write to it
      if (freenect_process_events_timeout(context, &wait) < 0) return KinectFault::kEventsFailed;
      if (frames_this_connection > 0 && backoff_s != config.initial_backoff_s) {
        backoff_s = config.initial_backoff_s;
        published_backoff_s.store(backoff_s, std::memory_order_relaxed);
      }
      if (steady_now_s() - last_frame_time_s > config.stall_timeout_s) return KinectFault::kStalled;
    }
    return KinectFault::kNone;
  }

  void run() {
    while (!stop_requested.load(std::memory_order_relaxed)) {
      state.store(KinectState::kConnecting, std::memory_order_relaxed);
      connect_attempts.fetch_add(1, std::memory_order_relaxed);
      KinectFault fault = connect();
      const bool connected = fault == KinectFault::kNone;
      if (connected) fault = stream();
      disconnect();
      if (stop_requested.load(std::memory_order_relaxed)) break;
      last_fault.store(fault, std::memory_order_relaxed);
      if (connected && frames_this_connection > 0) {
        connection_losses.fetch_add(1, std::memory_order_relaxed);
      } else {
        connect_failures.fetch_add(1, std::memory_order_relaxed);
      }
      state.store(KinectState::kDisconnected, std::memory_order_relaxed);
      published_backoff_s.store(backoff_s, std::memory_order_relaxed);
      {
        std::unique_lock lock(wake_mutex);
        wake.wait_for(lock, std::chrono::duration<double>(backoff_s),
                      [this] { return stop_requested.load(std::memory_order_relaxed); });
      }
      // A connection that produced frames reset the back-off to the initial
      // value during stream(); this failure doubles it for the next one.
      backoff_s = std::min(backoff_s * 2.0, config.max_backoff_s);
    }
    state.store(KinectState::kStopped, std::memory_order_relaxed);
  }

  KinectSourceConfig config;
  DepthTable table;
  std::vector<Slot> slots;
  std::vector<std::uint16_t> raw_buffer;
  SpscIndexRing free_slots;   // consumer -> acquisition thread
  SpscIndexRing ready_slots;  // acquisition thread -> consumer

  KinectSource::FrameListener frame_listener = nullptr;  // set before start()
  void* frame_listener_context = nullptr;

  // Acquisition thread state.
  freenect_context* context = nullptr;
  freenect_device* device = nullptr;
  bool device_open = false;
  bool depth_started = false;
  bool tilt_update_ok = false;
  bool accel_valid = false;
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  std::uint64_t frames_this_connection = 0;
  double last_frame_time_s = 0.0;
  double backoff_s = 0.0;

  // Shared.
  std::thread thread;
  std::atomic<bool> stop_requested{false};
  std::mutex wake_mutex;
  std::condition_variable wake;
  std::atomic<KinectState> state{KinectState::kStopped};
  std::atomic<KinectFault> last_fault{KinectFault::kNone};
  std::atomic<std::uint64_t> connect_attempts{0};
  std::atomic<std::uint64_t> connect_failures{0};
  std::atomic<std::uint64_t> connection_losses{0};
  std::atomic<std::uint64_t> frames_received{0};
  std::atomic<std::uint64_t> frames_dropped{0};
  std::atomic<double> published_backoff_s{0.0};
};

KinectSource::KinectSource(const KinectSourceConfig& config, const DepthRange& range) {
  check_config(config, range);
  impl_ = std::make_unique<Impl>(config, range);
}

KinectSource::~KinectSource() { stop(); }

void KinectSource::start() {
  if (impl_->thread.joinable()) throw std::logic_error("KinectSource::start: already started");
  if (fakenect_loaded()) {
    const char* dump_dir = std::getenv(kFakenectPathVariable);
    if (dump_dir == nullptr) {
      throw InputError(kFakenectPathVariable, "not set, but the fakenect libfreenect is loaded (it would exit(1))");
    }
    validate_fakenect_dump(dump_dir);
  }
  impl_->stop_requested.store(false);
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

void KinectSource::set_frame_listener(FrameListener listener, void* context) {
  if (impl_->thread.joinable()) throw std::logic_error("KinectSource::set_frame_listener: set it before start()");
  impl_->frame_listener = listener;
  impl_->frame_listener_context = context;
}

void KinectSource::stop() {
  if (!impl_->thread.joinable()) return;
  {
    std::lock_guard lock(impl_->wake_mutex);
    impl_->stop_requested.store(true);
  }
  impl_->wake.notify_all();
  impl_->thread.join();
}

bool KinectSource::try_pop(KinectFrame& frame) {
  int index = -1;
  if (!impl_->ready_slots.pop(index)) return false;
  frame = impl_->slots[static_cast<std::size_t>(index)].frame;
  return true;
}

void KinectSource::release(const KinectFrame& frame) {
  if (frame.slot < 0 || frame.slot >= impl_->config.pool_size) return;
  impl_->free_slots.push(frame.slot);
}

KinectStatus KinectSource::status() const {
  KinectStatus s;
  s.state = impl_->state.load(std::memory_order_relaxed);
  s.last_fault = impl_->last_fault.load(std::memory_order_relaxed);
  s.connect_attempts = impl_->connect_attempts.load(std::memory_order_relaxed);
  s.connect_failures = impl_->connect_failures.load(std::memory_order_relaxed);
  s.connection_losses = impl_->connection_losses.load(std::memory_order_relaxed);
  s.frames_received = impl_->frames_received.load(std::memory_order_relaxed);
  s.frames_dropped = impl_->frames_dropped.load(std::memory_order_relaxed);
  s.backoff_s = impl_->published_backoff_s.load(std::memory_order_relaxed);
  return s;
}

const KinectSourceConfig& KinectSource::config() const { return impl_->config; }

}  // namespace travd::kinect
