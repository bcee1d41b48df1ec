// Doorbell: timeouts are honoured, rings wake a sleeper promptly, rings that
// come before the wait are kept, and a ring with nobody asleep stays in
// user space.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "rt/doorbell.hpp"

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using travd::rt::Doorbell;

TEST_CASE("wait_for times out when nobody rings, and not early") {
  Doorbell bell;
  const auto timeout = 60ms;
  const auto start = Clock::now();
  const bool rung = bell.wait_for(timeout);
  const auto elapsed = Clock::now() - start;
  CHECK_FALSE(rung);
  CHECK(elapsed >= 0.8 * timeout);
  CHECK(elapsed < 2s);  // the timeout ends the wait, however loaded the machine
  CHECK_FALSE(bell.wait_for(0ns));
  CHECK_FALSE(bell.wait_for(-5ms));
}

TEST_CASE("a ring from another thread wakes the sleeper long before its timeout") {
  Doorbell bell;
  std::atomic<bool> payload_written{false};
  std::atomic<bool> waiter_started{false};
  bool rung = false;
  bool payload_seen = false;
  Clock::duration waited{};
  std::thread waiter([&] {
    waiter_started.store(true);
    const auto start = Clock::now();
    rung = bell.wait_for(10s);
    waited = Clock::now() - start;
    payload_seen = payload_written.load(std::memory_order_relaxed);  // ordered by the ring
  });
  while (!waiter_started.load()) std::this_thread::yield();
  // Ring only once it waits: a fixed sleep here is a guess that a loaded
  // machine can beat (the ring comes first, no system call is needed and the
  // wake_syscalls check below fails).
  while (!bell.consumer_waiting()) std::this_thread::yield();
  std::this_thread::sleep_for(5ms);  // most likely inside the futex by now; not needed for the checks
  payload_written.store(true, std::memory_order_relaxed);
  bell.ring();
  waiter.join();
  CHECK(rung);
  CHECK(payload_seen);
  CHECK(waited < 3s);
  CHECK(bell.wake_syscalls() >= 1);  // it was asleep, so the ring had to enter the kernel
}

TEST_CASE("rings before the wait are kept and coalesce into one wake-up") {
  Doorbell bell;
  for (int i = 0; i < 5; ++i) bell.ring();
  CHECK(bell.wake_syscalls() == 0);  // nobody waiting: no system call
  const auto start = Clock::now();
  CHECK(bell.wait_for(5s));
  CHECK(Clock::now() - start < 1s);
  CHECK_FALSE(bell.wait_for(20ms));  // the burst was one pending ring, now consumed
  bell.ring();
  CHECK(bell.try_consume());
  CHECK_FALSE(bell.try_consume());
}

TEST_CASE("ping-pong between two threads never loses a wake-up") {
  // Each side rings only after the other has rung, so one lost wake-up would
  // stall the exchange for a full 2 s timeout and be counted.
  Doorbell to_consumer;
  Doorbell to_producer;
  constexpr std::uint64_t kRounds = 5000;
  std::atomic<std::uint64_t> sent{0};
  std::uint64_t consumer_timeouts = 0;
  std::uint64_t consumer_received = 0;
  std::thread consumer([&] {
    while (consumer_received < kRounds) {
      if (!to_consumer.wait_for(2s)) {
        ++consumer_timeouts;
        if (consumer_timeouts > 2) break;
        continue;
      }
      consumer_received = sent.load(std::memory_order_relaxed);
      to_producer.ring();
    }
  });
  std::uint64_t producer_timeouts = 0;
  const auto start = Clock::now();
  for (std::uint64_t i = 1; i <= kRounds && producer_timeouts <= 2; ++i) {
    sent.store(i, std::memory_order_relaxed);
    to_consumer.ring();
    while (!to_producer.wait_for(2s)) {
      if (++producer_timeouts > 2) break;
    }
  }
  const auto elapsed = Clock::now() - start;
  consumer.join();
  CHECK(consumer_timeouts == 0);
  CHECK(producer_timeouts == 0);
  CHECK(consumer_received == kRounds);
  const double round_trip_us = std::chrono::duration<double, std::micro>(elapsed).count() / kRounds;
  WARN("doorbell ping-pong round trip: " << round_trip_us << " us; wake syscalls "
                                         << to_consumer.wake_syscalls() + to_producer.wake_syscalls());
}

TEST_CASE("rings with nobody asleep never enter the kernel") {
  Doorbell bell;
  constexpr int kRings = 100000;
  int consumed = 0;
  const auto start = Clock::now();
  for (int i = 0; i < kRings; ++i) {
    bell.ring();
    if (i % 2 == 1 && bell.try_consume()) ++consumed;  // a consumer polling after every second ring
  }
  const auto elapsed = Clock::now() - start;
  CHECK(consumed == kRings / 2);
  CHECK(bell.wake_syscalls() == 0);
  const double per_ring_ns = std::chrono::duration<double, std::nano>(elapsed).count() / kRings;
  WARN("ring() without waiter: " << per_ring_ns << " ns each (incl. try_consume)");
}
