// The range and number formatters every "must be in" message uses.
#include <catch2/catch.hpp>

#include <limits>

#include "core/value_range.hpp"

TEST_CASE("value range: numbers read back exactly and always look like TOML floats", "[core][value_range]") {
  CHECK(travd::format_number(1.0) == "1.0");
  CHECK(travd::format_number(0.05) == "0.05");
  CHECK(travd::format_number(-3.0) == "-3.0");
  CHECK(travd::format_number(1e-7) == "1e-07");
  CHECK(std::stod(travd::format_number(0.1 + 0.2)) == 0.1 + 0.2);
  CHECK(travd::format_number(std::numeric_limits<double>::infinity()) == "inf");
  CHECK(travd::format_number(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(travd::format_number(std::numeric_limits<double>::quiet_NaN()) == "nan");
}

TEST_CASE("value range: open and closed ends, real and integer bounds", "[core][value_range]") {
  CHECK(travd::format_range(travd::closed(0.0, 90.0)) == "[0.0, 90.0]");
  CHECK(travd::format_range(travd::open_closed(0.0, 0.5)) == "(0.0, 0.5]");
  CHECK(travd::format_range(travd::closed_open(1.0, 2.0)) == "[1.0, 2.0)");
  CHECK(travd::format_range(travd::open_open(-1.0, 1.0)) == "(-1.0, 1.0)");
  CHECK(travd::format_range(travd::closed(1.0, 8.0), true) == "[1, 8]");
  CHECK(travd::format_range(travd::ValueRange{}) == "[-inf, inf]");
}
