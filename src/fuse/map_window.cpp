#include "fuse/map_window.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace travd {
namespace {

// int64 throughout, so a centre at the int32 limits cannot overflow.
constexpr std::int64_t kLowest = std::numeric_limits<std::int32_t>::min();
constexpr std::int64_t kHighest = std::numeric_limits<std::int32_t>::max();

struct AxisPlacement {
  std::int32_t min_index;
  bool exact;
};

AxisPlacement place_axis(double cell_m, double centre_m, int size_cells) {
  const double index = std::floor(centre_m / cell_m);
  // Written so that NaN fails the comparison: it is not exact and lands on 0.
  bool exact = index >= static_cast<double>(kLowest) && index <= static_cast<double>(kHighest);
  std::int64_t centre = 0;
  if (exact) {
    centre = static_cast<std::int64_t>(index);
  } else if (index > 0.0) {
    centre = kHighest;
  } else if (index < 0.0) {
    centre = kLowest;
  }
  const std::int64_t wanted = centre - size_cells / 2;
  const std::int64_t min_index = std::clamp(wanted, kLowest, kHighest - (size_cells - 1));
  exact = exact && min_index == wanted;
  return {static_cast<std::int32_t>(min_index), exact};
}

}  // namespace

WindowPlacement place_window(double cell_m, const Eigen::Vector2d& centre_m, int width_cells,
                             int height_cells) noexcept {
  const AxisPlacement x = place_axis(cell_m, centre_m.x(), width_cells);
  const AxisPlacement y = place_axis(cell_m, centre_m.y(), height_cells);
  return {x.min_index, y.min_index, x.exact && y.exact};
}

}  // namespace travd
