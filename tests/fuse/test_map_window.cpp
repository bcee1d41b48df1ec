// place_window(): the cells a published window covers. Expectations follow
// from the contract: min = floor(centre / cell) - size / 2, moved inside the
// int32 index range when it has to be, exact only when nothing was moved.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>

#include "fuse/map_window.hpp"

using travd::place_window;
using travd::WindowPlacement;

namespace {
constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
constexpr double kCellM = 0.05;
}  // namespace

TEST_CASE("the centre's cell is column size / 2, for odd and even sizes", "[fuse][map_window]") {
  // 0.512 / 0.05 = 10.24 -> cell 10; -0.01 / 0.05 -> cell -1.
  const WindowPlacement odd = place_window(kCellM, {0.512, -0.01}, 7, 5);
  CHECK(odd.min_ix == 10 - 3);
  CHECK(odd.min_iy == -1 - 2);
  CHECK(odd.exact);
  const WindowPlacement even = place_window(kCellM, {0.512, -0.01}, 8, 6);
  CHECK(even.min_ix == 10 - 4);
  CHECK(even.min_iy == -1 - 3);
  CHECK(even.exact);
  const WindowPlacement one = place_window(kCellM, {0.512, -0.01}, 1, 1);
  CHECK(one.min_ix == 10);
  CHECK(one.min_iy == -1);
}

TEST_CASE("negative coordinates round down, not towards zero", "[fuse][map_window]") {
  // -0.26 / 0.05 = -5.2 -> cell -6; exactly -0.25 -> cell -5.
  CHECK(place_window(kCellM, {-0.26, -0.25}, 1, 1).min_ix == -6);
  CHECK(place_window(kCellM, {-0.26, -0.25}, 1, 1).min_iy == -5);
  CHECK(place_window(kCellM, {-0.0, 0.0}, 4, 4).min_ix == -2);
  CHECK(place_window(kCellM, {-1e-12, 0.0}, 4, 4).min_ix == -1 - 2);
}

TEST_CASE("a window at the int32 limits is moved inside the index range", "[fuse][map_window]") {
  // The centre's cell exactly at the limits: the window would leave the range.
  const double at_max = static_cast<double>(kMax) + 0.5;
  const double at_min = static_cast<double>(kMin) + 0.5;
  const WindowPlacement high = place_window(1.0, {at_max, 0.0}, 200, 3);
  CHECK(high.min_ix == kMax - 199);
  CHECK_FALSE(high.exact);
  const WindowPlacement low = place_window(1.0, {0.0, at_min}, 3, 200);
  CHECK(low.min_iy == kMin);
  CHECK_FALSE(low.exact);
  // Just inside: nothing moves.
  const WindowPlacement fits_high = place_window(1.0, {static_cast<double>(kMax) - 100.0 + 0.5, 0.0}, 201, 1);
  CHECK(fits_high.min_ix == kMax - 200);
  CHECK(fits_high.exact);
  const WindowPlacement fits_low = place_window(1.0, {static_cast<double>(kMin) + 100.0 + 0.5, 0.0}, 201, 1);
  CHECK(fits_low.min_ix == kMin);
  CHECK(fits_low.exact);
  // One cell further and the window is moved back.
  const WindowPlacement over_high = place_window(1.0, {static_cast<double>(kMax) - 99.0 + 0.5, 0.0}, 201, 1);
  CHECK(over_high.min_ix == kMax - 200);
  CHECK_FALSE(over_high.exact);
}

TEST_CASE("far beyond the range, infinite or NaN centres saturate", "[fuse][map_window]") {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const WindowPlacement far = place_window(kCellM, {1e300, -1e300}, 4, 4);
  CHECK(far.min_ix == kMax - 3);
  CHECK(far.min_iy == kMin);
  CHECK_FALSE(far.exact);
  const WindowPlacement infinite = place_window(kCellM, {-inf, inf}, 4, 4);
  CHECK(infinite.min_ix == kMin);
  CHECK(infinite.min_iy == kMax - 3);
  CHECK_FALSE(infinite.exact);
  // NaN: the centre's cell is taken as 0, and the result is flagged.
  const WindowPlacement not_a_number = place_window(kCellM, {nan, 0.0}, 4, 4);
  CHECK(not_a_number.min_ix == -2);
  CHECK(not_a_number.min_iy == -2);
  CHECK_FALSE(not_a_number.exact);
}
