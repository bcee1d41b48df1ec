// The travd daemon: the real-time pipeline that turns depth frames into the
// published traversability map, and everything around it that the robot and
// the field engineer talk to.
//
// Threads (one per stage, each pinned / SCHED_FIFO as [threads] says):
//   acquire  -> normals -> label (grid + labels + pose) -> fuse (map + publish)
// joined by Boost.Lockfree spsc rings of FramePool indices. Fusion and
// publishing share a thread: fusion costs ~0.1 ms per frame, and a separate
// publisher would need its own copy of the map window every frame (a copy
// as large as the publish itself). A stage that finds several frames queued
// takes the newest and drops the older ones (counted): a fresh map beats a
// complete one. Every ring has room for the whole pool, so a push never fails.
//
// Real-time contract of the four stage threads in steady state: no heap
// allocation, no lock, no blocking system call other than waiting for input
// (with a timeout, so stop requests and staleness are noticed), no
// synchronous log write. Messages go through per-thread lock-free rings that
// housekeeping() prints. The exceptions are named where they happen: the
// replay source decodes PNGs with libpng (which allocates; the live Kinect
// path does not), and the shm/UDP outputs make their one system call each.
//
// Housekeeping (the caller's thread, e.g. main, ~10 Hz): prints queued
// messages, builds the status document and the map snapshot for the status
// socket, queries slow diagnostics (CAN controller over netlink), and tells
// the caller whether the pipeline made progress (for the systemd watchdog).
//
// Start-up errors (bad config values the stages refuse, missing sequence,
// shm or socket failures, CAN socket) throw from the constructor or start()
// with the file/key/subsystem and errno named; afterwards nothing throws.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "config/config.hpp"

namespace travd::daemon {

class DepthSource;  // daemon/depth_source.hpp

struct HousekeepingResult {
  bool first_map_published = false;  // at least one map is out on every output
  bool progress = false;  // every stage thread has run its loop since the previous call
  std::uint32_t degraded_bits = 0;
  std::string status_line;  // short human summary (systemd STATUS=)
};

class Daemon {
 public:
  // config_text: the effective config, served by {"cmd":"config"}.
  Daemon(const TravdConfig& config, std::string config_text);
  // The same with a depth source built by the caller (tests, tools); config's
  // [daemon] source is then ignored.
  Daemon(const TravdConfig& config, std::string config_text, std::unique_ptr<DepthSource> source);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Opens the sensors and outputs and starts the threads.
  void start();
  // Call periodically from one thread (not a stage thread).
  HousekeepingResult housekeeping();
  // Stops and joins the threads; the shm map is marked WRITER_STOPPED and the
  // status socket removed. Idempotent; well under a second.
  void stop();

  // The status document, built by the same function the socket's copy is
  // (daemon/status_document.hpp), fresh; housekeeping thread only.
  [[nodiscard]] nlohmann::json status();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace travd::daemon
