// Live Kinect v1 depth acquisition through libfreenect.
//
// Purpose: turn the driver's 11-bit depth callbacks into metric DepthImages in
// a preallocated pool, with the frame's device timestamp, its host arrival
// time and the Kinect's own accelerometer (a gravity fallback when no IMU is
// fitted), and keep doing so across unplugging and replugging.
//
// Threads: start() runs the acquisition loop on its own thread (the only
// thread that calls libfreenect); one consumer thread calls try_pop/release.
// Frame hand-over uses two single-producer single-consumer index rings over
// pool_size DepthImage slots, so neither side locks or allocates per frame.
// When the consumer holds every slot, new frames are dropped (counted), never
// queued and never blocking the driver.
//
// Connection life cycle: connecting -> streaming -> (loss) -> disconnected ->
// wait back-off -> connecting ... A loss is: libfreenect init/open/start
// failing, freenect_process_events_timeout returning < 0, or no depth frame
// for stall_timeout_s while streaming. The back-off starts at
// initial_backoff_s, doubles after every failed attempt up to max_backoff_s,
// and returns to initial_backoff_s once a connection delivers a frame. After
// start() the source never throws; faults appear only in status().
//
// Accelerometer: freenect_update_tilt_state every accel_period_s (a control
// transfer on the motor subdevice), converted by freenect_get_mks_accel. The
// vector is the driver's, in the accelerometer's own axes, m/s^2 (specific
// force: a resting sensor reads ~9.81 m/s^2 in magnitude); mapping it into the
// camera optical frame is left to the caller, through the config's
// accel_axes_in_camera (default: a real Kinect v1's axes, kinect_calibration.hpp).
// accel_valid is false until a reading succeeded and while its magnitude is
// outside [0.5 g, 1.5 g] (an all-zero state means "no reading yet").
//
// fakenect: see kinect/fakenect_dump.hpp. When the fakenect shim is the loaded
// libfreenect, start() validates the FAKENECT_PATH dump first (InputError),
// because fakenect exit()s the process on a bad dump. At the end of a dump the
// source reports a loss and keeps retrying with back-off, receiving nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "core/axis_permutation.hpp"
#include "core/types.hpp"
#include "kinect/kinect_calibration.hpp"

namespace travd::kinect {

// The [kinect] table of the config file is this struct (src/config): its keys
// are the members below, and the IR intrinsics' fx_px, fy_px, cx_px, cy_px.
// events_timeout_s, pool_size and the intrinsics' size are not config keys.
struct KinectSourceConfig {
  int device_index = 0;
  double initial_backoff_s = 0.5;
  double max_backoff_s = 8.0;
  // Longest wait inside one freenect_process_events_timeout: bounds how long
  // stop() takes on real hardware.
  double events_timeout_s = 0.1;
  // Streaming with no depth frame for this long counts as a loss.
  double stall_timeout_s = 2.0;
  double accel_period_s = 0.1;
  // DepthImage slots shared between the driver thread and the consumer; the
  // consumer may hold pool_size - 1 frames at once without causing drops.
  int pool_size = 4;
  // The depth image's pinhole model (kinect/kinect_calibration.hpp); the
  // source only hands it on, every stage then uses it.
  Intrinsics intrinsics = ir_intrinsics_default();
  // Rotation taking accelerometer-axis vectors into the camera optical frame
  // (column i: camera direction of accelerometer axis i; the config writes it
  // as a signed permutation, core/axis_permutation.hpp). Like intrinsics the
  // source only hands it on: KinectFrame::accel_mps2 stays in sensor axes.
  Eigen::Matrix3d accel_axes_in_camera = rotation_from_axes(kAccelAxesInCamera, "kinect::kAccelAxesInCamera");
};

// The metric range the 11-bit depth table keeps; depths outside become 0.
// Not a [kinect] key: the daemon passes the normals' range ([normals]
// min_depth_m, max_depth_m), so out-of-range depths never reach them.
struct DepthRange {
  double min_m = 0.4;
  double max_m = 8.0;
};

enum class KinectState : std::uint8_t { kStopped, kConnecting, kStreaming, kDisconnected };

enum class KinectFault : std::uint8_t {
  kNone,
  kInitFailed,      // freenect_init
  kOpenFailed,      // freenect_open_device (no Kinect at device_index)
  kStartFailed,     // depth mode / buffer / start_depth
  kEventsFailed,    // freenect_process_events_timeout < 0 (unplugged; fakenect: end of dump)
  kStalled,         // no depth frame for stall_timeout_s
};

struct KinectStatus {
  KinectState state = KinectState::kStopped;
  KinectFault last_fault = KinectFault::kNone;
  std::uint64_t connect_attempts = 0;
  std::uint64_t connect_failures = 0;  // attempts that never reached streaming
  std::uint64_t connection_losses = 0;  // streaming connections that ended in a fault
  std::uint64_t frames_received = 0;   // depth callbacks
  std::uint64_t frames_dropped = 0;    // callbacks that found no free slot
  double backoff_s = 0.0;              // the wait before the next attempt
};

struct KinectFrame {
  const DepthImage* depth = nullptr;  // valid until release(); 640x480, metres
  int slot = -1;
  std::uint64_t sequence = 0;          // received-frame count from 0 across reconnects; gaps = drops
  std::uint32_t device_timestamp = 0;  // libfreenect's frame timestamp (device clock)
  double receive_time_s = 0.0;         // steady_clock seconds at the callback
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  bool accel_valid = false;
};

class KinectSource {
 public:
  static constexpr int kWidthPx = 640;
  static constexpr int kHeightPx = 480;

  // Allocates the pool and builds the depth table over range. Throws
  // std::invalid_argument for a config out of range (positive finite
  // durations, initial <= max back-off, 0 <= min < max depth, pool_size >= 2).
  explicit KinectSource(const KinectSourceConfig& config, const DepthRange& range = {});
  ~KinectSource();  // stop()s
  KinectSource(const KinectSource&) = delete;
  KinectSource& operator=(const KinectSource&) = delete;

  // Starts the acquisition thread. Throws InputError when the fakenect shim is
  // loaded and FAKENECT_PATH is unset or names an invalid dump;
  // std::logic_error when already started. Device absence is not an error.
  void start();
  // Joins the thread; returns within about max(events_timeout_s, the gap
  // between two fakenect records). Frames already queued can still be popped.
  void stop();

  // Consumer side. try_pop hands out the oldest unconsumed frame; each popped
  // frame must be passed to release() exactly once, after which its depth
  // slot is reused.
  bool try_pop(KinectFrame& frame);
  // Called on the acquisition thread right after each frame becomes poppable,
  // so a consumer can sleep until then instead of polling. It must not block
  // (e.g. ring a doorbell). Set before start(); nullptr = none.
  using FrameListener = void (*)(void* context) noexcept;
  void set_frame_listener(FrameListener listener, void* context);
  void release(const KinectFrame& frame);

  [[nodiscard]] KinectStatus status() const;
  [[nodiscard]] const KinectSourceConfig& config() const;
  [[nodiscard]] Intrinsics intrinsics() const { return config().intrinsics; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace travd::kinect
