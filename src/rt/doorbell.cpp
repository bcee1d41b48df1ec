#include "rt/doorbell.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <ctime>

namespace travd::rt {
namespace {

static_assert(std::atomic<std::uint32_t>::is_always_lock_free &&
                  sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t),
              "the futex word must be a plain 32-bit integer in memory");

std::uint32_t* futex_word(std::atomic<std::uint32_t>& word) noexcept {
  return reinterpret_cast<std::uint32_t*>(&word);
}

// 0 when woken (or the word changed / EINTR: the caller re-checks either
// way), ETIMEDOUT once the absolute CLOCK_MONOTONIC deadline has passed.
int futex_wait_until(std::atomic<std::uint32_t>& word, std::uint32_t expected, const timespec& deadline) noexcept {
  // FUTEX_WAIT_BITSET takes an absolute deadline on CLOCK_MONOTONIC (without
  // FUTEX_CLOCK_REALTIME), which is the clock steady_clock uses on Linux.
  const long rc = syscall(SYS_futex, futex_word(word), FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG, expected, &deadline,
                          nullptr, FUTEX_BITSET_MATCH_ANY);
  if (rc == 0) return 0;
  return errno == ETIMEDOUT ? ETIMEDOUT : 0;
}

timespec to_monotonic_timespec(std::chrono::steady_clock::time_point deadline) noexcept {
  const auto since_epoch_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count();
  if (since_epoch_ns <= 0) return timespec{0, 0};
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(since_epoch_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(since_epoch_ns % 1'000'000'000);
  return ts;
}

}  // namespace

void Doorbell::wake_consumer() noexcept {
  wake_syscalls_.fetch_add(1, std::memory_order_relaxed);
  syscall(SYS_futex, futex_word(rung_), FUTEX_WAKE | FUTEX_PRIVATE_FLAG, 1, nullptr, nullptr, 0);
}

bool Doorbell::wait_for(std::chrono::nanoseconds timeout) noexcept {
  if (timeout <= std::chrono::nanoseconds::zero()) return try_consume();
  // Cap so now + timeout cannot overflow; a year is "forever" for a stage.
  constexpr std::chrono::nanoseconds kMaxTimeout = std::chrono::hours(24 * 365);
  if (timeout > kMaxTimeout) timeout = kMaxTimeout;
  return wait_until(std::chrono::steady_clock::now() + timeout);
}

bool Doorbell::wait_until(std::chrono::steady_clock::time_point deadline) noexcept {
  if (try_consume()) return true;  // the common busy case: no system call
  static_assert(std::chrono::steady_clock::is_steady);
  const timespec deadline_ts = to_monotonic_timespec(deadline);

  waiting_.store(1, std::memory_order_seq_cst);
  bool rung = false;
  for (;;) {
    if (rung_.exchange(0, std::memory_order_seq_cst) != 0) {
      rung = true;
      break;
    }
    // Sleeps only while the word is still 0, so a ring between the exchange
    // above and this call makes the kernel return at once (EAGAIN).
    if (futex_wait_until(rung_, 0, deadline_ts) == ETIMEDOUT) {
      rung = try_consume();  // a ring that raced with the timeout still counts
      break;
    }
  }
  // A producer that still sees 1 only makes one harmless extra FUTEX_WAKE.
  waiting_.store(0, std::memory_order_relaxed);
  return rung;
}

}  // namespace travd::rt
