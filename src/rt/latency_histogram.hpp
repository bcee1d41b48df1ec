// Lock-free latency statistics for the pipeline threads.
//
// Purpose: each stage thread records how long its frames took; the
// housekeeping/status thread reads p50/p99/max/mean at any time, without a
// lock and without ever making the stage thread wait or allocate.
//
// Contract:
// - LatencyHistogram has exactly ONE writer thread (record_*) and any number
//   of reader threads (snapshot). record_*() is wait-free: a few relaxed
//   atomic loads/stores, no read-modify-write, no allocation, no system call.
//   Two writers would lose counts (never crash): give each thread its own.
// - Buckets are log-linear in nanoseconds: one bucket [0, 1.024 us), then 32
//   equal buckets per power of two from 1.024 us to 17.18 s (relative width
//   1/32 .. 1/64 of the value, i.e. <= 3.2 %), then one overflow bucket.
//   Minimum, maximum and sum are kept exactly.
// - snapshot() copies the counters into a plain LatencySnapshot; while the
//   writer runs, the copy may be a few records out of step between buckets,
//   count, min, max and sum (each value is a real recorded state of its own
//   counter). Once the writer is quiescent the copy is exact.
// - LatencySnapshot::percentile_ms(q) takes q in [0, 1] and interpolates
//   linearly inside the bucket holding rank q * count, clamped to the exact
//   [min, max]; so it is within one bucket width of the true order statistic.
//   With no records every statistic is NaN (nlohmann::json writes null).
// - RelaxedCounter: a monotonic event counter (drops, errors) on its own
//   cache line; add() from any thread, get() from any thread.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace travd::rt {

// Bucket geometry, shared by the histogram and its snapshot.
namespace latency_buckets {
inline constexpr int kSubBucketBits = 5;  // 32 buckets per power of two
inline constexpr std::size_t kSubBuckets = std::size_t{1} << kSubBucketBits;
inline constexpr int kFirstOctave = 10;   // 2^10 ns = 1.024 us
inline constexpr int kLastOctave = 33;    // last octave [2^33, 2^34) ns = [8.6 s, 17.2 s)
inline constexpr std::size_t kOctaves = static_cast<std::size_t>(kLastOctave - kFirstOctave + 1);
inline constexpr std::size_t kCount = 1 + kOctaves * kSubBuckets + 1;  // underflow + log-linear + overflow
inline constexpr std::size_t kOverflow = kCount - 1;
inline constexpr std::uint64_t kOverflowLower_ns = std::uint64_t{1} << (kLastOctave + 1);

constexpr std::size_t index_of(std::uint64_t value_ns) noexcept {
  if (value_ns < (std::uint64_t{1} << kFirstOctave)) return 0;
  const int octave = static_cast<int>(std::bit_width(value_ns)) - 1;
  if (octave > kLastOctave) return kOverflow;
  const std::size_t sub = static_cast<std::size_t>(value_ns >> (octave - kSubBucketBits)) & (kSubBuckets - 1);
  return 1 + static_cast<std::size_t>(octave - kFirstOctave) * kSubBuckets + sub;
}

constexpr std::uint64_t lower_ns(std::size_t index) noexcept {
  if (index == 0) return 0;
  if (index >= kOverflow) return kOverflowLower_ns;
  const std::size_t linear = index - 1;
  const int octave = kFirstOctave + static_cast<int>(linear / kSubBuckets);
  const std::uint64_t mantissa = kSubBuckets + linear % kSubBuckets;
  return mantissa << (octave - kSubBucketBits);
}

// Exclusive upper edge; the overflow bucket is open-ended (max uint64).
constexpr std::uint64_t upper_ns(std::size_t index) noexcept {
  if (index >= kOverflow) return std::numeric_limits<std::uint64_t>::max();
  return lower_ns(index + 1);
}
}  // namespace latency_buckets

struct LatencySnapshot {
  std::array<std::uint64_t, latency_buckets::kCount> bucket_counts{};
  std::uint64_t count = 0;  // sum of bucket_counts, so percentiles are self-consistent
  std::uint64_t min_ns = 0;
  std::uint64_t max_ns = 0;
  std::uint64_t sum_ns = 0;

  double percentile_ms(double quantile) const noexcept;
  double min_ms() const noexcept;
  double max_ms() const noexcept;
  double mean_ms() const noexcept;
};

class alignas(64) LatencyHistogram {
 public:
  LatencyHistogram() noexcept;
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  void record_ns(std::uint64_t value_ns) noexcept {
    // Single writer: load + store instead of fetch_add keeps the hot path
    // free of locked instructions; readers still see whole values.
    auto& bucket = buckets_[latency_buckets::index_of(value_ns)];
    bucket.store(bucket.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    sum_ns_.store(sum_ns_.load(std::memory_order_relaxed) + value_ns, std::memory_order_relaxed);
    if (value_ns < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(value_ns, std::memory_order_relaxed);
    if (value_ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(value_ns, std::memory_order_relaxed);
  }

  // Negative durations (a clock stepped between two stamps) count as 0.
  void record(std::chrono::nanoseconds duration) noexcept {
    record_ns(duration.count() > 0 ? static_cast<std::uint64_t>(duration.count()) : 0);
  }

  // Seconds as double, e.g. from frame timestamps. Negative counts as 0;
  // NaN is not recorded (it has no place in a latency distribution).
  void record_s(double duration_s) noexcept {
    if (std::isnan(duration_s)) return;
    if (duration_s <= 0.0) {
      record_ns(0);
      return;
    }
    constexpr double kMax_ns = 1.8e19;  // just under 2^64
    const double value_ns = duration_s * 1e9;
    record_ns(value_ns >= kMax_ns ? static_cast<std::uint64_t>(kMax_ns) : static_cast<std::uint64_t>(value_ns));
  }

  // From any thread; out is a plain struct, nothing is allocated.
  void snapshot(LatencySnapshot& out) const noexcept;
  LatencySnapshot snapshot() const noexcept {
    LatencySnapshot out;
    snapshot(out);
    return out;
  }

 private:
  std::array<std::atomic<std::uint64_t>, latency_buckets::kCount> buckets_;
  // Written by the same thread as the buckets, so they may share lines with
  // them; alignas on the class keeps other objects' hot data off these lines.
  std::atomic<std::uint64_t> sum_ns_{0};
  std::atomic<std::uint64_t> min_ns_{std::numeric_limits<std::uint64_t>::max()};
  std::atomic<std::uint64_t> max_ns_{0};
};

// A drop/error counter that several threads may bump. Own cache line, so a
// counter bumped by one stage never invalidates another stage's data.
struct alignas(64) RelaxedCounter {
  std::atomic<std::uint64_t> value{0};

  void add(std::uint64_t n = 1) noexcept { value.fetch_add(n, std::memory_order_relaxed); }
  std::uint64_t get() const noexcept { return value.load(std::memory_order_relaxed); }
};

}  // namespace travd::rt
