// The formatters of value_range.hpp.
#include "core/value_range.hpp"

#include <array>
#include <charconv>
#include <cmath>

namespace travd {

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string format_range(const ValueRange& range, bool integer) {
  const auto bound = [integer](double v) {
    return integer ? std::to_string(static_cast<long long>(v)) : format_number(v);
  };
  return std::string(range.min_open ? "(" : "[") + bound(range.min) + ", " + bound(range.max) +
         (range.max_open ? ")" : "]");
}

}  // namespace travd
