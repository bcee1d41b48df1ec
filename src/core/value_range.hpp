// A numeric interval with open or closed ends: the one form in which a
// stage states the valid range of a configuration value, so that the stage's
// own validate() and the TOML loader's table (src/config) check and print the
// same range. Open ends are written "(" / ")".
//
// Contract: constexpr, header only; contains() is false for NaN.
#pragma once

#include <limits>

namespace travd {

struct ValueRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  [[nodiscard]] constexpr bool contains(double v) const {
    const bool above = min_open ? v > min : v >= min;
    const bool below = max_open ? v < max : v <= max;
    return above && below;
  }
};

constexpr ValueRange closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr ValueRange open_closed(double lo, double hi) { return {lo, hi, true, false}; }
constexpr ValueRange closed_open(double lo, double hi) { return {lo, hi, false, true}; }
constexpr ValueRange open_open(double lo, double hi) { return {lo, hi, true, true}; }

}  // namespace travd
