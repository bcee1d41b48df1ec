// The one clock of every daemon timestamp: CLOCK_MONOTONIC in nanoseconds.
//
// Contract: header-only; one clock_gettime (vDSO, no system call on x86-64),
// never allocates or blocks; safe on the real-time threads.
#pragma once

#include <time.h>

#include <cstdint>

namespace travd::rt {

inline std::int64_t monotonic_now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace travd::rt
