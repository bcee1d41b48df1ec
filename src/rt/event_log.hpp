// Messages from a real-time thread, printed by another.
//
// Purpose: a stage thread must not write to stderr (a blocking system call,
// and libc's stdio takes a lock), yet its faults must reach the journal.
// post() formats into a fixed-size line and pushes it into a preallocated
// single-producer single-consumer ring; the housekeeping thread drain()s the
// ring and prints.
//
// Contract: one posting thread, one draining thread. post() never allocates,
// locks or blocks; when the ring is full the line is dropped and counted
// (lost()), so a flood costs lines, not latency. Lines are cut at 239 bytes.
#pragma once

#include <atomic>
#include <cstdarg>
#include <cstdint>
#include <cstdio>

#include <boost/lockfree/spsc_queue.hpp>

namespace travd::rt {

class EventLog {
 public:
  // printf-style; false (and counted) when the ring is full.
  bool post(const char* format, ...) noexcept __attribute__((format(printf, 2, 3))) {
    Line line;
    va_list args;
    va_start(args, format);
    std::vsnprintf(line.text, sizeof line.text, format, args);
    va_end(args);
    if (!ring_.push(line)) {
      lost_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }
  // Calls sink(const char*) for every queued line, oldest first.
  template <typename Sink>
  void drain(Sink&& sink) {
    Line line;
    while (ring_.pop(line)) sink(line.text);
  }
  [[nodiscard]] std::uint64_t lost() const { return lost_.load(std::memory_order_relaxed); }

 private:
  struct Line {
    char text[240];
  };
  boost::lockfree::spsc_queue<Line, boost::lockfree::capacity<32>> ring_;
  std::atomic<std::uint64_t> lost_{0};
};

}  // namespace travd::rt
