// Publishes a robot-centred window of the traversability map in POSIX shared
// memory for the motion controller (layout and reader protocol:
// include/travd/travd_shm.h).
//
// Purpose: the controller needs the latest map near the robot at its own
// rate without sockets, parsing or a dependency on travd's C++ code; the
// daemon must never wait for it. One ShmMapWriter owns one segment.
//
// Contract:
//  - The constructor validates the name (shm_name_problem: "/name", no NUL) and window
//    size (1..TRAVD_SHM_MAX_SIDE_CELLS per side), removes a segment left by an
//    earlier daemon under the same name (readers that still map it keep valid
//    memory and see it go stale), creates a fresh one with the given mode
//    (applied exactly, whatever the umask), sizes it once, reserves its pages
//    (so a full /dev/shm fails here, not as SIGBUS later) and maps it. Any
//    failure throws InputError whose file() is the segment name and whose
//    message names the failing call, strerror(errno) and the errno value.
//  - publish() never allocates, never blocks and makes no system call other
//    than clock_gettime. It computes the window into a private buffer and
//    holds the seqlock only for the copy into the segment. The window is
//    placed by place_window() (fuse/map_window.hpp), as the UDP output places
//    it: column 0 / row 0 is the map cell floor(centre / cell_m) - size / 2,
//    so its cells are the map's cells exactly (window origin = that index *
//    cell_m). Cells the map has never observed (including everything outside
//    its bounds) are published as unobserved. A centre place_window() cannot
//    place exactly (non-finite, or a window that would leave the int32 cell
//    index range) throws InputError (file() = segment name) and leaves the
//    segment's previous map in place.
//  - Liveness (the rule is travd_shm.h's): the constructor and every
//    publish() set heartbeat_ns; heartbeat() advances it alone, for the
//    owner to call at least every TRAVD_SHM_HEARTBEAT_PERIOD_MS while it
//    publishes nothing (no allocation, no system call but clock_gettime).
//    liveness_max_age_ms is TRAVD_SHM_LIVENESS_MAX_AGE_MS.
//  - can_place() says, without throwing or allocating, whether publish()
//    could place a window at that centre: the owner can keep an absurd pose
//    off the throwing path (and flag it) instead of catching.
//  - The destructor marks the map TRAVD_SHM_DEGRADED_WRITER_STOPPED (so a
//    controller stops trusting it at once rather than after a timeout),
//    unmaps, and unlinks the name when unlink_on_destroy is set and the name
//    still refers to this writer's segment.
//  - Not thread-safe: one thread publishes.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>
#include <sys/types.h>

#include "fuse/cell_summary.hpp"
#include "fuse/traversability_map.hpp"

namespace travd {

// "" when name is one ShmMapWriter accepts: shm_open's portable form, one
// leading '/' and no other, short enough for NAME_MAX, no NUL (shm_open
// would stop there and open another segment); else why not. The config
// loader checks [shm] name with it, so `travd check-config` refuses the same.
std::string shm_name_problem(const std::string& name);

// Robot (base) pose in the map frame.
struct RobotPose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::uint32_t pose_state = 0;  // how it was obtained (travd_pose_state.h); 0: not reported
};

// The [shm] table of the config file is this struct (src/config), keys by
// member name except unlink_on_destroy (not a key); [shm] enabled is the
// daemon's (whether it builds a writer).
struct ShmWriterConfig {
  std::string name = "/travd_map";  // shm_open name
  // The window, centred on the camera.
  int width_cells = 200;
  int height_cells = 200;
  // Permission bits of the segment: 0640 lets a controller in the daemon's
  // group read it while nobody else can.
  mode_t mode = 0640;
  bool unlink_on_destroy = true;
};

class ShmMapWriter {
 public:
  explicit ShmMapWriter(const ShmWriterConfig& config);
  ShmMapWriter(const std::string& name, int width_cells, int height_cells)
      : ShmMapWriter(ShmWriterConfig{name, width_cells, height_cells}) {}
  ~ShmMapWriter();
  ShmMapWriter(const ShmMapWriter&) = delete;
  ShmMapWriter& operator=(const ShmMapWriter&) = delete;

  // capture_time_ns: CLOCK_MONOTONIC time of the depth frame the map includes.
  // degraded_bits: TRAVD_SHM_DEGRADED_* bits of the pipeline (0 = healthy).
  void publish(const TraversabilityMap& map, double centre_x_m, double centre_y_m, const RobotPose& pose,
               std::uint64_t capture_time_ns, std::uint32_t degraded_bits);

  // Advances heartbeat_ns only (the map stays as it is).
  void heartbeat() noexcept;
  [[nodiscard]] bool can_place(double centre_x_m, double centre_y_m, double cell_m) const noexcept;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] int width_cells() const { return width_cells_; }
  [[nodiscard]] int height_cells() const { return height_cells_; }
  [[nodiscard]] std::size_t size_bytes() const { return size_bytes_; }
  // Maps published so far (the header's map_sequence of the latest one).
  [[nodiscard]] std::uint64_t map_sequence() const { return map_sequence_; }

 private:
  void begin_write();
  void end_write();

  std::string name_;
  int width_cells_;
  int height_cells_;
  bool unlink_on_destroy_;
  std::size_t size_bytes_ = 0;
  int fd_ = -1;
  void* base_ = nullptr;
  std::uint32_t sequence_ = 0;  // the seqlock word; only this writer changes it
  std::uint64_t map_sequence_ = 0;
  std::uint32_t last_degraded_bits_ = 0;
  std::vector<CellSummary> summaries_;  // one window of cells, sized once
  std::vector<std::uint32_t> staging_;  // the same window packed
};

}  // namespace travd
