// LatencyHistogram against distributions whose order statistics are known
// exactly, plus the single-writer / many-reader and no-allocation contracts.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include "rt/latency_histogram.hpp"
#include "support/counting_allocator.hpp"

namespace lb = travd::rt::latency_buckets;
using travd::rt::LatencyHistogram;
using travd::rt::LatencySnapshot;

namespace {

double bucket_width_ms(std::uint64_t value_ns) {
  const std::size_t i = lb::index_of(value_ns);
  return static_cast<double>(lb::upper_ns(i) - lb::lower_ns(i)) * 1e-6;
}

// Exact order statistic with the same rank convention as percentile_ms:
// the smallest value with at least q * n values at or below it.
std::uint64_t exact_quantile_ns(std::vector<std::uint64_t> values, double q) {
  std::sort(values.begin(), values.end());
  const double rank = q * static_cast<double>(values.size());
  std::size_t k = static_cast<std::size_t>(std::ceil(rank));
  if (k == 0) k = 1;
  return values[k - 1];
}

}  // namespace

TEST_CASE("bucket edges are contiguous and at most 5 % wide from 1 us to 10 s") {
  CHECK(lb::index_of(0) == 0);
  CHECK(lb::index_of(1'024) == 1);  // first log-linear bucket starts at 1.024 us
  CHECK(lb::index_of(10'000'000'000ull) < lb::kOverflow);
  CHECK(lb::index_of(lb::kOverflowLower_ns) == lb::kOverflow);
  CHECK(lb::index_of(~0ull) == lb::kOverflow);
  for (std::size_t i = 1; i < lb::kOverflow; ++i) {
    const std::uint64_t lower = lb::lower_ns(i);
    const std::uint64_t upper = lb::upper_ns(i);
    INFO("bucket " << i << " [" << lower << ", " << upper << ")");
    REQUIRE(upper > lower);
    REQUIRE(lb::index_of(lower) == i);
    REQUIRE(lb::index_of(upper - 1) == i);
    REQUIRE(lb::lower_ns(i + 1) == upper);
    REQUIRE(static_cast<double>(upper - lower) / static_cast<double>(lower) <= 0.05);
  }
}

TEST_CASE("uniform 1..1000 us: percentiles within one bucket, min/max/mean exact") {
  LatencyHistogram histogram;
  std::vector<std::uint64_t> values;
  for (std::uint64_t us = 1; us <= 1000; ++us) values.push_back(us * 1000);
  // Recorded in a scrambled order: the result must not depend on it.
  for (std::size_t i = 0; i < values.size(); ++i) histogram.record_ns(values[(i * 617) % values.size()]);

  const LatencySnapshot s = histogram.snapshot();
  CHECK(s.count == 1000);
  CHECK(s.min_ms() == 0.001);
  CHECK(s.max_ms() == 1.0);
  CHECK(s.mean_ms() == Approx(0.5005).epsilon(1e-12));
  CHECK(std::abs(s.percentile_ms(0.5) - 0.5) <= bucket_width_ms(500'000));
  CHECK(std::abs(s.percentile_ms(0.99) - 0.99) <= bucket_width_ms(990'000));
  CHECK(s.percentile_ms(0.0) == 0.001);
  CHECK(s.percentile_ms(1.0) == 1.0);
  for (double q : {0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.999}) {
    const std::uint64_t exact = exact_quantile_ns(values, q);
    INFO("q = " << q << " exact " << exact << " ns");
    CHECK(std::abs(s.percentile_ms(q) - static_cast<double>(exact) * 1e-6) <= bucket_width_ms(exact));
  }
}

TEST_CASE("heavy-tailed spread over 2 us .. 5 s stays within one bucket of the exact order statistic") {
  LatencyHistogram histogram;
  std::vector<std::uint64_t> values;
  std::uint64_t state = 12345;
  for (int i = 0; i < 20000; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;  // LCG: reproducible
    const double u = static_cast<double>(state >> 11) / 9007199254740992.0;
    // Log-uniform between 2 us and 5 s: equal mass per octave.
    const auto ns = static_cast<std::uint64_t>(2000.0 * std::pow(2.5e6, u));
    values.push_back(ns);
    histogram.record_ns(ns);
  }
  const LatencySnapshot s = histogram.snapshot();
  REQUIRE(s.count == values.size());
  CHECK(s.min_ns == *std::min_element(values.begin(), values.end()));
  CHECK(s.max_ns == *std::max_element(values.begin(), values.end()));
  for (double q : {0.001, 0.05, 0.5, 0.9, 0.99, 0.9999}) {
    const std::uint64_t exact = exact_quantile_ns(values, q);
    INFO("q = " << q << " exact " << exact << " ns");
    CHECK(std::abs(s.percentile_ms(q) - static_cast<double>(exact) * 1e-6) <= bucket_width_ms(exact));
  }
}

TEST_CASE("empty histogram reports NaN, odd inputs land where documented") {
  LatencyHistogram histogram;
  LatencySnapshot empty = histogram.snapshot();
  CHECK(empty.count == 0);
  CHECK(std::isnan(empty.percentile_ms(0.5)));
  CHECK(std::isnan(empty.max_ms()));
  CHECK(std::isnan(empty.mean_ms()));

  histogram.record(std::chrono::nanoseconds(-5));      // clock step: counts as 0
  histogram.record_s(std::nan(""));                     // not recorded
  histogram.record_s(100.0);                            // beyond the last octave: overflow bucket
  histogram.record(std::chrono::microseconds(250));
  const LatencySnapshot s = histogram.snapshot();
  CHECK(s.count == 3);
  CHECK(s.bucket_counts[0] == 1);
  CHECK(s.bucket_counts[lb::kOverflow] == 1);
  CHECK(s.min_ms() == 0.0);
  CHECK(s.max_ms() == 100000.0);
  CHECK(s.percentile_ms(1.0) == 100000.0);
  CHECK(std::isnan(s.percentile_ms(std::nan(""))));
}

TEST_CASE("one writer, concurrent readers: snapshots are monotonic and bounded, the final one exact") {
  auto histogram = std::make_unique<LatencyHistogram>();
  constexpr std::uint64_t kRecords = 200000;
  std::atomic<bool> writer_done{false};
  std::atomic<int> snapshots{0};
  std::thread writer([&] {
    // Writes overlap reads whatever the scheduler does: the writer starts
    // after the first snapshot and takes turns with the reader every 1000
    // records until the reader has taken a few.
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      while (i % 1000 == 0 && snapshots.load() < static_cast<int>(i / 1000 / 20) + 1) std::this_thread::yield();
      histogram->record_ns(1000 + (i % 5000) * 1000);  // 1 us .. 5 ms
    }
    writer_done.store(true, std::memory_order_release);
  });
  std::uint64_t previous_count = 0;
  bool monotonic = true;
  bool bounded = true;
  LatencySnapshot s;
  while (!writer_done.load(std::memory_order_acquire)) {
    histogram->snapshot(s);
    snapshots.fetch_add(1);
    monotonic = monotonic && s.count >= previous_count;
    previous_count = s.count;
    if (s.count > 0) {
      const double p99 = s.percentile_ms(0.99);
      bounded = bounded && p99 >= s.min_ms() && p99 <= s.max_ms() && s.max_ms() <= 5.0;
    }
  }
  writer.join();
  CHECK(monotonic);
  CHECK(bounded);
  CHECK(snapshots.load() >= 10);
  histogram->snapshot(s);
  CHECK(s.count == kRecords);
  CHECK(s.min_ms() == 0.001);
  CHECK(s.max_ms() == 5.0);
}

TEST_CASE("record and snapshot allocate nothing after construction") {
  auto histogram = std::make_unique<LatencyHistogram>();
  auto snapshot = std::make_unique<LatencySnapshot>();
  travd::rt::RelaxedCounter drops;
  const long before = travd::test::allocation_count();
  for (std::uint64_t i = 0; i < 10000; ++i) {
    histogram->record_ns(i * 997);
    histogram->record_s(1e-3);
    drops.add();
  }
  histogram->snapshot(*snapshot);
  const double p99 = snapshot->percentile_ms(0.99);
  CHECK(travd::test::allocation_count() == before);
  CHECK(snapshot->count == 20000);
  CHECK(p99 > 0.0);
  CHECK(drops.get() == 10000);
}

TEST_CASE("RelaxedCounter counts every add from several threads and owns its cache line") {
  STATIC_REQUIRE(alignof(travd::rt::RelaxedCounter) == 64);
  STATIC_REQUIRE(sizeof(travd::rt::RelaxedCounter) == 64);
  STATIC_REQUIRE(alignof(LatencyHistogram) == 64);
  travd::rt::RelaxedCounter counter;
  std::thread a([&] { for (int i = 0; i < 50000; ++i) counter.add(); });
  std::thread b([&] { for (int i = 0; i < 50000; ++i) counter.add(2); });
  a.join();
  b.join();
  CHECK(counter.get() == 150000);
}
