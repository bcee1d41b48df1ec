// Thread placement for the daemon's pipeline threads: name, CPU pinning and
// SCHED_FIFO priority, plus per-thread CPU time.
//
// Purpose: each pipeline thread asks once, at its start, for the placement
// the config gives it ([threads] *_cpu, *_fifo_priority). Missing privileges
// or a CPU that does not exist must not stop the daemon: the thread runs
// unpinned / SCHED_OTHER and the daemon says so ONCE, in one line.
//
// Contract:
// - place_current_thread() acts on the calling thread only. It never fails:
//   whatever was refused (EPERM for SCHED_FIFO without CAP_SYS_NICE or
//   RLIMIT_RTPRIO, a cpu >= online_cpu_count(), a cpu outside the cpuset,
//   a priority outside 1..99) is reported in PlacementResult, and the thread
//   keeps running with the kernel's defaults for that part. It builds the
//   message string (may allocate: call it at thread start, not per frame).
// - fifo_priority 0 asks for SCHED_OTHER explicitly, so a thread never keeps
//   a real-time policy inherited from the thread that created it.
// - Thread names longer than 15 characters are truncated (kernel limit).
// - ThreadPlacementReport collects the results of all pipeline threads
//   without locks: the main thread declares the threads (constructor), each
//   thread fills its own preallocated slot exactly once and publishes it
//   with a release flag, the main thread waits until all are in and prints
//   summary_line() once.
// - thread_cpu_time_s(thread) is valid while the thread is running or
//   exited-but-not-joined (NaN when the kernel no longer knows it); never
//   pass a joined/detached-and-gone thread. current_thread_cpu_time_s() is
//   always valid and cheap (vDSO), so a stage may publish its own CPU time.
#pragma once

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "rt/doorbell.hpp"

namespace travd::rt {

struct ThreadPlacement {
  int cpu = -1;            // -1: unpinned; otherwise 0 .. online_cpu_count()-1
  int fifo_priority = 0;   // 0: SCHED_OTHER; 1..99: SCHED_FIFO at that priority
};

struct PlacementResult {
  bool pinned = false;     // pinned to the requested cpu (false when none was asked)
  bool fifo = false;       // running SCHED_FIFO at the requested priority
  int affinity_errno = 0;  // why pinning was refused (EINVAL for a cpu that is not online)
  int sched_errno = 0;     // why the scheduling policy was refused (EPERM typically)
  // Empty when everything asked for was granted; otherwise what was refused
  // and what the thread runs with instead, e.g.
  // "SCHED_FIFO 50 refused (EPERM: no CAP_SYS_NICE, RLIMIT_RTPRIO 0), running SCHED_OTHER".
  std::string message;

  bool granted() const noexcept { return message.empty(); }
};

// Online CPUs (sysconf); at least 1.
int online_cpu_count() noexcept;

// thread_name: <= 15 characters (longer is truncated); nullptr leaves the name.
PlacementResult place_current_thread(const char* thread_name, const ThreadPlacement& placement);

// CPU time consumed so far by a thread / the calling thread, in seconds;
// NaN when the kernel cannot tell.
double thread_cpu_time_s(pthread_t thread) noexcept;
double current_thread_cpu_time_s() noexcept;

struct ThreadRequest {
  std::string name;  // also the pthread name, so <= 15 characters
  ThreadPlacement placement;
};

class ThreadPlacementReport {
 public:
  // Main thread, before any of the threads starts. One slot per request.
  explicit ThreadPlacementReport(std::vector<ThreadRequest> requests);
  ThreadPlacementReport(const ThreadPlacementReport&) = delete;
  ThreadPlacementReport& operator=(const ThreadPlacementReport&) = delete;

  std::size_t size() const noexcept { return requests_.size(); }
  const ThreadRequest& request(std::size_t slot) const { return requests_.at(slot); }

  // From the thread of `slot` itself, once at its start: applies the
  // requested name and placement to the calling thread and records the
  // result. Throws std::out_of_range for a slot that does not exist.
  PlacementResult apply_to_current_thread(std::size_t slot);

  // Records a result obtained some other way; false (and nothing changes)
  // if the slot was already recorded. Throws std::out_of_range as above.
  bool record(std::size_t slot, PlacementResult result);

  std::size_t recorded_count() const noexcept { return recorded_.load(std::memory_order_acquire); }
  bool all_recorded() const noexcept { return recorded_count() == size(); }

  // Main thread only (the single consumer of the internal doorbell): waits
  // until every slot is recorded; false on timeout.
  bool wait_all_recorded(std::chrono::nanoseconds timeout) noexcept;

  // nullptr until the slot is recorded; afterwards the result never changes.
  const PlacementResult* result(std::size_t slot) const noexcept;

  // "" when every thread has reported and got what it asked for; otherwise
  // one line "travd: threads: NAME: MESSAGE; NAME: MESSAGE" listing refused
  // placements and threads that have not reported ("placement not reported").
  std::string summary_line() const;

 private:
  struct alignas(64) Slot {
    PlacementResult result;
    std::atomic<bool> claimed{false};  // one writer per slot, even on misuse
    std::atomic<bool> ready{false};    // release: result is complete
  };

  std::vector<ThreadRequest> requests_;
  std::unique_ptr<Slot[]> slots_;
  std::atomic<std::size_t> recorded_{0};
  Doorbell slot_recorded_;
};

}  // namespace travd::rt
