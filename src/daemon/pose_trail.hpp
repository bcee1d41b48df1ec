// The robot's recent path, for the pictures (`travctl snapshot`): a bounded
// ring of past map-plane positions.
//
// Contract: kept by the housekeeping (main) thread from the fuse thread's
// MapSummary, never by a stage thread. The ring is allocated once, at
// construction; add() never allocates. A position is kept when it lies at
// least min_step_m from the last one kept (a standing robot does not flush
// its path), non-finite ones are ignored, and when full the oldest is
// overwritten. points() (allocates; for the snapshot) returns oldest first.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace travd::daemon {

class PoseTrail {
 public:
  PoseTrail(std::size_t capacity, double min_step_m) : ring_(capacity == 0 ? 1 : capacity), min_step_m_(min_step_m) {}

  void add(double x_m, double y_m) noexcept {
    if (!std::isfinite(x_m) || !std::isfinite(y_m)) return;
    if (size_ > 0) {
      const auto& last = ring_[(next_ + ring_.size() - 1) % ring_.size()];
      if (std::hypot(x_m - last[0], y_m - last[1]) < min_step_m_) return;
    }
    ring_[next_] = {x_m, y_m};
    next_ = (next_ + 1) % ring_.size();
    if (size_ < ring_.size()) ++size_;
  }

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return ring_.size(); }

  [[nodiscard]] std::vector<std::array<double, 2>> points() const {
    std::vector<std::array<double, 2>> out;
    out.reserve(size_);
    const std::size_t first = (next_ + ring_.size() - size_) % ring_.size();
    for (std::size_t i = 0; i < size_; ++i) out.push_back(ring_[(first + i) % ring_.size()]);
    return out;
  }

 private:
  std::vector<std::array<double, 2>> ring_;
  std::size_t next_ = 0;
  std::size_t size_ = 0;
  double min_step_m_;
};

}  // namespace travd::daemon
