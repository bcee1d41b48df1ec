#include "rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace travd::rt {
namespace {
// Division (correctly rounded) rather than * 1e-6, so whole microseconds
// come out as the nearest double to the decimal value (1000 ns -> 0.001).
constexpr double kNsPerMs = 1e6;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

LatencyHistogram::LatencyHistogram() noexcept {
  for (auto& bucket : buckets_) bucket.store(0, std::memory_order_relaxed);
}

void LatencyHistogram::snapshot(LatencySnapshot& out) const noexcept {
  std::uint64_t count = 0;
  for (std::size_t i = 0; i < latency_buckets::kCount; ++i) {
    out.bucket_counts[i] = buckets_[i].load(std::memory_order_relaxed);
    count += out.bucket_counts[i];
  }
  out.count = count;
  out.sum_ns = sum_ns_.load(std::memory_order_relaxed);
  out.max_ns = max_ns_.load(std::memory_order_relaxed);
  const std::uint64_t min_ns = min_ns_.load(std::memory_order_relaxed);
  // Before the first record the minimum still holds its sentinel.
  out.min_ns = min_ns > out.max_ns ? out.max_ns : min_ns;
  if (count == 0) {
    out.min_ns = 0;
    out.max_ns = 0;
  }
}

double LatencySnapshot::percentile_ms(double quantile) const noexcept {
  if (count == 0 || std::isnan(quantile)) return kNaN;
  const double q = std::clamp(quantile, 0.0, 1.0);
  const double rank = q * static_cast<double>(count);
  std::uint64_t below = 0;
  for (std::size_t i = 0; i < latency_buckets::kCount; ++i) {
    const std::uint64_t in_bucket = bucket_counts[i];
    if (in_bucket == 0) continue;
    if (static_cast<double>(below + in_bucket) >= rank) {
      // The open overflow bucket ends at the exact maximum.
      const double lower = static_cast<double>(latency_buckets::lower_ns(i));
      const double upper = i == latency_buckets::kOverflow
                               ? std::max(lower, static_cast<double>(max_ns))
                               : static_cast<double>(latency_buckets::upper_ns(i));
      const double fraction = (rank - static_cast<double>(below)) / static_cast<double>(in_bucket);
      double value_ns = lower + fraction * (upper - lower);
      // A snapshot taken while the writer ran can be slightly out of step; the
      // exact extremes still bound any honest estimate.
      if (min_ns <= max_ns) value_ns = std::clamp(value_ns, static_cast<double>(min_ns), static_cast<double>(max_ns));
      return value_ns / kNsPerMs;
    }
    below += in_bucket;
  }
  return static_cast<double>(max_ns) / kNsPerMs;  // only reachable through rounding of rank
}

double LatencySnapshot::min_ms() const noexcept {
  return count == 0 ? kNaN : static_cast<double>(min_ns) / kNsPerMs;
}

double LatencySnapshot::max_ms() const noexcept {
  return count == 0 ? kNaN : static_cast<double>(max_ns) / kNsPerMs;
}

double LatencySnapshot::mean_ms() const noexcept {
  return count == 0 ? kNaN : static_cast<double>(sum_ns) / static_cast<double>(count) / kNsPerMs;
}

}  // namespace travd::rt
