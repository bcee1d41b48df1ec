// Degrees <-> radians, written once. Config keys and reports speak degrees
// (units in the names: `_deg`), the maths radians.
//
// Contract: constexpr, pure. Both multiply first and divide by the constant
// last, `deg * pi / 180` as every call site wrote it before this header, so
// thresholds derived from config (the slope limit's cosine, for one) keep
// their exact float value and boundary tests keep their meaning.
#pragma once

#include <numbers>

namespace travd {

constexpr double radians_from_degrees(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double degrees_from_radians(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace travd
