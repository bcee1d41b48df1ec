#include <catch2/catch.hpp>

#include <cmath>

#include "kinect/kinect_depth.hpp"

using namespace travd::kinect;

namespace {
double fit_depth_m(int raw) { return 1.0 / (raw * -0.0030711016 + 3.3309495161); }
}  // namespace

TEST_CASE("depth table matches the raw disparity fit for every raw value", "[unit]") {
  const double min_m = 0.4, max_m = 8.0;
  const DepthTable table = make_depth_table(min_m, max_m);
  int valid = 0;
  for (int raw = 0; raw < 2047; ++raw) {
    const double inverse = raw * -0.0030711016 + 3.3309495161;
    const double z = inverse > 0.0 ? 1.0 / inverse : 0.0;
    const double expected = (z >= min_m && z <= max_m) ? z : 0.0;
    INFO("raw " << raw);
    REQUIRE(table[static_cast<std::size_t>(raw)] == Approx(expected).epsilon(1e-6));
    if (expected > 0.0) ++valid;
  }
  CHECK(table[2047] == 0.0f);
  // Raw 0 is 0.300 m (below 0.4 m), the pole lies near raw 1084.6; the valid
  // band is [raw(0.4 m), raw(8 m)].
  const int first = static_cast<int>(std::ceil((1.0 / min_m - 3.3309495161) / -0.0030711016));
  const int last = static_cast<int>(std::floor((1.0 / max_m - 3.3309495161) / -0.0030711016));
  CHECK(valid == last - first + 1);
}

TEST_CASE("raw_to_metres and metres_to_raw invert each other", "[unit]") {
  CHECK(raw_to_metres(0) == Approx(1.0 / 3.3309495161));
  CHECK(raw_to_metres(2047) == 0.0);
  CHECK(raw_to_metres(-1) == 0.0);
  CHECK(raw_to_metres(1100) == 0.0);  // beyond the pole
  for (int raw = 0; raw < 1084; ++raw) {
    INFO("raw " << raw);
    REQUIRE(metres_to_raw(raw_to_metres(raw)) == raw);
  }
  CHECK(metres_to_raw(0.0) == -1);
  CHECK(metres_to_raw(0.2) == -1);  // nearer than raw 0
  CHECK(metres_to_raw(std::nan("")) == -1);
}

TEST_CASE("1.5 m quantises to the nearest raw step", "[unit]") {
  const int raw = metres_to_raw(1.5);
  const double z = fit_depth_m(raw);
  const double step_m = fit_depth_m(raw + 1) - fit_depth_m(raw);
  CHECK(step_m > 0.0);
  CHECK(std::abs(z - 1.5) <= 0.5 * step_m + 1e-12);
  CHECK(std::abs(fit_depth_m(raw - 1) - 1.5) > std::abs(z - 1.5));
  CHECK(std::abs(fit_depth_m(raw + 1) - 1.5) > std::abs(z - 1.5));
}

TEST_CASE("corrupt raw values above 2047 read as invalid", "[unit]") {
  const DepthTable table = make_depth_table(0.0, 100.0);
  CHECK(lookup_depth_m(table, 600) == Approx(fit_depth_m(600)));
  CHECK(lookup_depth_m(table, 2047) == 0.0f);
  CHECK(lookup_depth_m(table, 2048) == 0.0f);
  CHECK(lookup_depth_m(table, 0xffff) == 0.0f);
}
