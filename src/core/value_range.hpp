// A numeric interval with open or closed ends: the one form in which a
// stage states the valid range of a configuration value, so that the stage's
// own validate() and the TOML loader's table (src/config) check and print the
// same range. Open ends are written "(" / ")".
//
// Contract: ValueRange is constexpr; contains() is false for NaN. The two
// formatters (value_range.cpp) are the one spelling of a range and a number
// in every message that states one: the config loader's, `check-config
// --print`'s and the stages' own validate().
#pragma once

#include <limits>
#include <string>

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

// Shortest text that reads back as the same double, always TOML-float shaped
// ("1.0", "0.05", "inf", "nan").
std::string format_number(double value);

// "[0.0, 90.0]", "(0.0, 1.0)"; integer: the bounds as whole numbers ("[1, 8]").
std::string format_range(const ValueRange& range, bool integer = false);

}  // namespace travd
