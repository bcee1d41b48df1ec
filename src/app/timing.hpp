// Wall-clock timing for the commands that report speed (`travd bench`,
// `travd odometry`) and the benchmarks beside them: the steady clock, and the
// median a speed figure is quoted as (robust to the other work on a shared
// machine, where a mean is not).
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace travd::app {

using Clock = std::chrono::steady_clock;

inline double ms_between(Clock::time_point start, Clock::time_point end) {
  return std::chrono::duration<double, std::milli>(end - start).count();
}

inline double ms_since(Clock::time_point start) { return ms_between(start, Clock::now()); }

// The upper median (the element at size/2 once sorted); 0 for no samples.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace travd::app
