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
//
// Normals buffers. A slot's normal image (points and normals, 24 bytes a
// pixel: 7.4 MB at 640x480, six times its depth image) lives only from the
// normals stage to the label stage, so the slots do not each carry one: the
// pool holds kNormalsBuffers of them. The normals stage claims one
// (claim_normals(), normals thread only) and attaches it to its frame; the
// label stage detaches it when it has labelled the frame (release_normals());
// release() of a slot frees its buffer too, so a frame dropped on the way
// cannot leak one. Two suffice: one being labelled, the other being written
// or queued into the label stage. When both are out (the label stage is
// behind) the normals stage waits before it takes its next frame, so the
// frame it then takes is the newest. A third (the pool had three until
// 2026-12-18) only let an overloaded pipeline hand the label stage a frame
// one normals-time younger, for 7.4 MB resident at 640x480.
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
  DepthImage depth;  // its normal image, from the normals stage to the label stage: FramePool::normals_of()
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

// Which of n things are taken: claim() by one thread, release() by any; each
// flag on its own cache line.
class ClaimFlags {
 public:
  explicit ClaimFlags(std::size_t n);
  std::optional<std::uint16_t> claim();  // a free index (round robin), or nullopt
  void release(std::uint16_t index);
  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] std::size_t taken() const;

 private:
  struct alignas(64) Flag {
    std::atomic<bool> busy{false};
  };
  std::size_t n_;
  std::unique_ptr<Flag[]> flags_;
  std::size_t next_ = 0;  // where claim() starts looking
};

class FramePool {
 public:
  static constexpr std::size_t kMaxSlots = 64;  // = the rings' capacity (pipeline_state.hpp)
  static constexpr std::size_t kNormalsBuffers = 2;
  FramePool(std::size_t slots, const Intrinsics& intrinsics, std::size_t max_columns);

  // A free slot's index, or nullopt when every slot is in flight. Acquisition
  // thread only (one claimer keeps the scan simple and fair).
  std::optional<std::uint16_t> claim();
  // Frees the slot and the normals buffer attached to it, if any.
  void release(std::uint16_t index);

  // A free normals buffer, or nullopt when all are out. Normals thread only.
  std::optional<std::uint16_t> claim_normals() { return normals_owners_.claim(); }
  // Frees a claimed buffer never attached (a stage stopping with one in hand).
  void release_normals_buffer(std::uint16_t buffer) { normals_owners_.release(buffer); }
  // Hands a claimed buffer to the slot (its owner's thread).
  void attach_normals(std::uint16_t index, std::uint16_t buffer);
  // Frees the slot's normals buffer, if it has one (its owner's thread).
  void release_normals(std::uint16_t index);
  // The slot's attached normal image, or null (its owner's thread).
  [[nodiscard]] NormalImage* normals_of(std::uint16_t index) {
    return attached_[index] == kNoBuffer ? nullptr : normals_[attached_[index]].get();
  }

  [[nodiscard]] FrameSlot& slot(std::uint16_t index) { return *slots_[index]; }
  [[nodiscard]] std::size_t size() const { return slots_.size(); }
  [[nodiscard]] std::size_t in_flight() const { return slot_owners_.taken(); }
  [[nodiscard]] std::size_t normals_buffers() const { return normals_.size(); }
  [[nodiscard]] std::size_t normals_in_use() const { return normals_owners_.taken(); }

 private:
  static constexpr std::uint16_t kNoBuffer = 0xffff;
  std::vector<std::unique_ptr<FrameSlot>> slots_;
  std::vector<std::uint16_t> attached_;  // per slot: its normals buffer or kNoBuffer
  std::vector<std::unique_ptr<NormalImage>> normals_;
  ClaimFlags slot_owners_;
  ClaimFlags normals_owners_;
};

}  // namespace travd::daemon
