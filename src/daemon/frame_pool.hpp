// The frames in flight through the daemon's pipeline, allocated once at start.
//
// Purpose: every stage works on a FrameSlot it was handed by index through a
// ring (pipeline_state.hpp), so no stage allocates, copies a frame into a queue, or
// shares a buffer with another stage while working on it. A slot's buffers are
// sized for the camera at construction and never resized afterwards.
//
// Ownership: a slot is free or owned by exactly one stage. FramePool::claim()
// (acquisition thread only) takes a free slot; whichever stage is done with a
// frame (processed, or dropped as stale) release()s it, from any thread. Both
// are one atomic operation on the slot's own cache line: no lock, no wait.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/types.hpp"
#include "label/labeller.hpp"

namespace travd::daemon {

enum class Stage : std::uint8_t { kAcquire, kNormals, kLabel, kFuse };
inline constexpr std::size_t kStageCount = 4;
const char* to_string(Stage stage);

// Why a frame's map is less trustworthy (TRAVD_SHM_DEGRADED_* bits).
struct FrameSlot {
  DepthImage depth;
  NormalImage normals;
  FrameLabels labels;

  std::uint64_t sequence = 0;           // acquisition count from 0
  std::int64_t capture_time_ns = 0;     // CLOCK_MONOTONIC: when the camera took it (replay: its paced time)
  std::int64_t arrival_time_ns = 0;     // CLOCK_MONOTONIC: when it reached the daemon as a depth image
  std::optional<Eigen::Vector3d> gravity_cam;   // pointing down, camera optical frame; absent = unknown
  bool gravity_stale = false;                    // from a stale source or the fallback
  std::int64_t gravity_time_ns = 0;              // CLOCK_MONOTONIC of the gravity reading
  // The camera's orientation from the Xsens filter, when the frame's gravity
  // came from it fresh (the depth odometry's rotation prior); else absent.
  std::optional<Eigen::Quaterniond> imu_camera_to_world;
  std::optional<CameraToMap> ground_truth;       // replay only
  CameraToMap camera_to_map = CameraToMap::Identity();  // set by the label stage
  bool pose_reliable = true;
  std::uint32_t degraded_bits = 0;               // accumulated by the stages
  std::size_t valid_depth_pixels = 0;
  std::int64_t stage_end_ns[kStageCount] = {};   // CLOCK_MONOTONIC when each stage finished
};

class FramePool {
 public:
  static constexpr std::size_t kMaxSlots = 64;  // = the rings' capacity (pipeline_state.hpp)
  FramePool(std::size_t slots, const Intrinsics& intrinsics, std::size_t max_columns);

  // A free slot's index, or nullopt when every slot is in flight. Acquisition
  // thread only (one claimer keeps the scan simple and fair).
  std::optional<std::uint16_t> claim();
  void release(std::uint16_t index);

  [[nodiscard]] FrameSlot& slot(std::uint16_t index) { return *slots_[index]; }
  [[nodiscard]] std::size_t size() const { return slots_.size(); }
  [[nodiscard]] std::size_t in_flight() const;

 private:
  struct alignas(64) Owner {
    std::atomic<bool> busy{false};
  };
  std::vector<std::unique_ptr<FrameSlot>> slots_;
  std::unique_ptr<Owner[]> owners_;
  std::size_t next_ = 0;  // where claim() starts looking (round robin)
};

}  // namespace travd::daemon
