// The Kinect v1 error model: noise level, disparity quantisation, range gate,
// grazing-angle dropouts, reproducibility.
#include <catch2/catch.hpp>

#include <cmath>

#include "sim/kinect_model.hpp"

using travd::sim::KinectConfig;
using travd::sim::KinectModel;
using travd::sim::SimRandom;

namespace {

// The fit, written out independently of the code under test.
double fit_depth_m(int raw) { return 1.0 / (raw * -0.0030711016 + 3.3309495161); }

}  // namespace

TEST_CASE("sim kinect: noise sigma is 1.425e-3 z^2 (within 10%) at 1, 2, 3 m", "[sim][kinect]") {
  const KinectModel model;
  SimRandom rng(12345);
  for (const double z : {1.0, 2.0, 3.0}) {
    constexpr int kSamples = 20000;
    double sum = 0.0, sum_sq = 0.0;
    for (int i = 0; i < kSamples; ++i) {
      const double e = model.noisy_depth_m(z, rng) - z;
      sum += e;
      sum_sq += e * e;
    }
    const double mean = sum / kSamples;
    const double sigma = std::sqrt(sum_sq / kSamples - mean * mean);
    const double expected = 1.425e-3 * z * z;
    INFO("z = " << z << " m, sigma = " << sigma);
    CHECK(sigma == Approx(expected).epsilon(0.10));
    CHECK(std::abs(mean) < 5.0 * expected / std::sqrt(double{kSamples}));
  }
}

TEST_CASE("sim kinect: metres -> raw -> metres follows the disparity fit", "[sim][kinect]") {
  CHECK(travd::kinect::raw_to_metres(0) == Approx(1.0 / 3.3309495161));
  CHECK(travd::kinect::raw_to_metres(1000) == Approx(fit_depth_m(1000)));
  for (double z = 0.5; z <= 4.5; z += 0.0137) {
    const int raw = travd::kinect::metres_to_raw(z);
    REQUIRE(raw >= 0);
    REQUIRE(raw < 2047);
    // raw is the nearest integer of the fit's inverse...
    const double exact_raw = (1.0 / z - 3.3309495161) / -0.0030711016;
    CHECK(std::abs(raw - exact_raw) <= 0.5 + 1e-9);
    // ...and maps back through the fit, within half a quantisation step of z.
    const double back = travd::kinect::raw_to_metres(raw);
    CHECK(back == Approx(fit_depth_m(raw)).epsilon(1e-12));
    const double step_m = fit_depth_m(raw + 1) - fit_depth_m(raw);
    CHECK(std::abs(back - z) <= 0.5 * step_m + 1e-9);
  }
  // The step grows with z^2: about 3 mm at 1 m, about 5 cm at 4 m.
  const int r1 = travd::kinect::metres_to_raw(1.0);
  const int r4 = travd::kinect::metres_to_raw(4.0);
  CHECK(fit_depth_m(r1 + 1) - fit_depth_m(r1) == Approx(0.0030711016 * 1.0).epsilon(0.05));
  CHECK(fit_depth_m(r4 + 1) - fit_depth_m(r4) == Approx(0.0030711016 * 16.0).epsilon(0.05));
}

TEST_CASE("sim kinect: unrepresentable raw values and depths are invalid", "[sim][kinect]") {
  CHECK(travd::kinect::raw_to_metres(-1) == 0.0);
  CHECK(travd::kinect::raw_to_metres(2047) == 0.0);
  CHECK(travd::kinect::raw_to_metres(1085) == 0.0);  // past the fit's pole
  CHECK(travd::kinect::raw_to_metres(1084) > 100.0);
  CHECK(travd::kinect::metres_to_raw(0.2) == -1);    // nearer than raw 0
  CHECK(travd::kinect::metres_to_raw(0.0) == -1);
  CHECK(travd::kinect::metres_to_raw(-1.0) == -1);
  CHECK(travd::kinect::metres_to_raw(NAN) == -1);
  const auto table = travd::kinect::make_depth_table(0.5, 4.5);
  CHECK(table[1000] == Approx(fit_depth_m(1000)));
  CHECK(table[0] == 0.0f);  // 0.30 m, below the range
  CHECK(table[1070] == 0.0f);
  CHECK(table[2047] == 0.0f);
}

TEST_CASE("sim kinect: outside 0.5-4.5 m the measurement is invalid", "[sim][kinect]") {
  KinectConfig ideal;
  ideal.add_noise = false;
  const KinectModel model(ideal);
  SimRandom rng(1);
  CHECK(model.measure_m(0.3, 0.0, rng) == 0.0);
  CHECK(model.measure_m(0.45, 0.0, rng) == 0.0);
  CHECK(model.measure_m(4.7, 0.0, rng) == 0.0);
  CHECK(model.measure_m(8.0, 0.0, rng) == 0.0);
  CHECK(model.measure_m(0.6, 0.0, rng) == Approx(0.6).margin(0.001));
  CHECK(model.measure_m(4.3, 0.0, rng) == Approx(4.3).margin(0.03));
  // The gate applies after quantisation: the measured value itself is in range.
  const double z = model.measure_m(4.49, 0.0, rng);
  CHECK((z == 0.0 || (z >= 0.5 && z <= 4.5)));
}

TEST_CASE("sim kinect: dropouts rise with the grazing angle to certainty at 90 deg", "[sim][kinect]") {
  const KinectModel model;
  CHECK(model.dropout_probability(0.0) == 0.0);
  CHECK(model.dropout_probability(70.0) == 0.0);
  CHECK(model.dropout_probability(90.0) == 1.0);
  CHECK(model.dropout_probability(82.5) == Approx(0.25));  // halfway from 75 deg: (1/2)^2
  double previous = 0.0;
  for (double a = 75.5; a < 90.0; a += 0.5) {
    const double p = model.dropout_probability(a);
    CHECK(p > previous);
    previous = p;
  }
  // Observed rates through the full model, at 2 m.
  SimRandom rng(99);
  double last_rate = -1.0;
  for (const double angle : {60.0, 78.0, 83.0, 88.0, 89.99}) {
    int dropped = 0;
    constexpr int kSamples = 5000;
    for (int i = 0; i < kSamples; ++i) dropped += model.measure_m(2.0, angle, rng) == 0.0 ? 1 : 0;
    const double rate = static_cast<double>(dropped) / kSamples;
    INFO("angle " << angle << " deg: dropout rate " << rate);
    CHECK(rate > last_rate);
    CHECK(rate == Approx(model.dropout_probability(angle)).margin(0.03));
    last_rate = rate;
  }
}

TEST_CASE("sim kinect: the same seed gives the same frame, another seed another", "[sim][kinect]") {
  const KinectModel model;
  auto draw = [&](std::uint64_t seed, std::uint64_t frame) {
    SimRandom rng = SimRandom::for_stream(seed, 1, frame);
    double acc = 0.0;
    for (int i = 0; i < 100; ++i) acc += model.measure_m(1.0 + 0.03 * i, 10.0, rng) * (i + 1);
    return acc;
  };
  CHECK(draw(5, 0) == draw(5, 0));
  CHECK(draw(5, 0) != draw(5, 1));
  CHECK(draw(5, 0) != draw(6, 0));
}
