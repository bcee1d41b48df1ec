// A single-producer single-consumer triple buffer: the latest value of
// something one thread keeps updating (an IMU's gravity estimate), read by
// one other thread without a lock and without ever waiting.
//
// Contract: exactly one producer thread calls back() and publish(); exactly
// one consumer thread calls latest(). The producer fills back() and then
// publishes it; the consumer's latest() returns the most recently published
// value (or the default-constructed one before the first publish) and stays
// valid until its next latest() call. Neither side blocks, allocates or makes
// a system call; the hand-over is one atomic exchange, so there is no torn
// read and nothing for a thread sanitizer to object to. Values the consumer
// never got to see are simply overwritten (it wants the newest, not all).
#pragma once

#include <atomic>
#include <cstdint>

namespace travd {

template <typename T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  explicit TripleBuffer(const T& initial) : slots_{initial, initial, initial} {}

  // Producer: the slot to fill next (not visible to the consumer).
  T& back() { return slots_[back_]; }
  // Producer: makes back() the latest value and takes a free slot as the new back().
  void publish() {
    back_ = static_cast<std::uint8_t>(middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh),
                                                       std::memory_order_acq_rel) &
                                      kIndexMask);
  }

  // Consumer: the newest published value.
  const T& latest() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) != 0) {
      front_ = static_cast<std::uint8_t>(middle_.exchange(front_, std::memory_order_acq_rel) & kIndexMask);
    }
    return slots_[front_];
  }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;  // the middle slot holds a value the consumer has not taken

  T slots_[3]{};
  std::uint8_t back_ = 0;   // producer's
  std::uint8_t front_ = 2;  // consumer's
  std::atomic<std::uint8_t> middle_{1};
};

}  // namespace travd
