// Doorbell: the wake-up line from a pipeline stage's producer to its consumer.
//
// Purpose: a stage thread sleeps until the stage before it has queued work
// (or until a timeout, so it can check its stop flag and do housekeeping),
// without spinning and without a mutex/condition variable on the frame path.
//
// Contract:
// - ring() may be called from any thread (several producers are fine). It
//   never blocks, never allocates, never takes a lock, and makes a system
//   call only when the consumer is actually asleep in wait_*() and no earlier
//   ring is still pending. It is async-signal-safe.
// - Exactly ONE consumer thread calls wait_for()/wait_until()/try_consume().
// - The doorbell is binary: rings that arrive before the consumer looks are
//   not lost but coalesce into one pending ring, which the next wait
//   consumes. So a consumer must drain all queued work after each wake-up
//   (the daemon's consumers take the newest frame and drop the older ones).
// - wait_*() returns true only when it consumed a ring; false means the
//   timeout passed with no ring. Kernel-level spurious wake-ups (EINTR, a
//   stale FUTEX_WAKE) are absorbed inside, so false never comes early.
// - Memory ordering: everything the producer wrote before ring() is visible
//   to the consumer after a wait that returned true.
// - Do not destroy a Doorbell while a thread may still be inside ring() or
//   wait_*() (join the stage threads first).
//
// Why a futex on a std::atomic<uint32_t> rather than a POSIX sem_t: a
// semaphore counts, so a burst of N rings costs N posts and the consumer
// would have to drain the count; the futex word is a plain "rung" flag, so a
// burst coalesces for free, the no-waiter fast path is one atomic exchange
// plus one load, and wait_until() can hand the kernel an absolute
// CLOCK_MONOTONIC deadline (FUTEX_WAIT_BITSET), so retries after EINTR never
// stretch the timeout. TSan sees only the atomics, which carry all the
// synchronisation, so it models this correctly.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace travd::rt {

class Doorbell {
 public:
  Doorbell() = default;
  Doorbell(const Doorbell&) = delete;
  Doorbell& operator=(const Doorbell&) = delete;

  void ring() noexcept {
    // A ring that was already pending was (or will be) delivered by whoever
    // set it, so only the 0 -> 1 transition may need to wake the consumer.
    if (rung_.exchange(1, std::memory_order_seq_cst) != 0) return;
    // seq_cst pairs with the consumer's waiting_ store + rung_ load: either
    // we see it waiting, or it sees our ring before it sleeps.
    if (waiting_.load(std::memory_order_seq_cst) != 0) wake_consumer();
  }

  // Takes a pending ring without sleeping; true if there was one.
  bool try_consume() noexcept { return rung_.exchange(0, std::memory_order_acq_rel) != 0; }

  // Sleeps until rung (true) or until timeout has passed (false). A timeout
  // <= 0 only checks for a pending ring.
  bool wait_for(std::chrono::nanoseconds timeout) noexcept;

  // As wait_for, with an absolute steady_clock (CLOCK_MONOTONIC) deadline.
  bool wait_until(std::chrono::steady_clock::time_point deadline) noexcept;

  // How many times ring() had to enter the kernel: diagnostics, and the
  // evidence that rings with nobody waiting stay in user space.
  std::uint64_t wake_syscalls() const noexcept { return wake_syscalls_.load(std::memory_order_relaxed); }

  // True while the consumer is inside wait_*() past its fast path (asleep in
  // the kernel or about to be): a ring() now has to make the system call.
  // Diagnostics, and how a test knows the consumer sleeps without guessing a
  // delay.
  bool consumer_waiting() const noexcept { return waiting_.load(std::memory_order_seq_cst) != 0; }

 private:
  void wake_consumer() noexcept;

  // The futex word, on its own cache line: producers and the consumer both
  // write it, and nothing else should be dragged along.
  alignas(64) std::atomic<std::uint32_t> rung_{0};
  std::atomic<std::uint32_t> waiting_{0};
  std::atomic<std::uint64_t> wake_syscalls_{0};
};

}  // namespace travd::rt
