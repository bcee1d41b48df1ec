// PoseHistory: analytic interpolation, extrapolation, limits and refusals,
// and a writer/reader race that would expose a torn seqlock read.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "pose/camera_pose.hpp"
#include "pose/pose_history.hpp"

using travd::pose::BasePose;
using travd::pose::ExtrapolationMode;
using travd::pose::InsertResult;
using travd::pose::PoseFit;
using travd::pose::PoseHistory;
using travd::pose::PoseHistoryConfig;

namespace {

constexpr double kDeg = M_PI / 180.0;

BasePose pose_at(double time_s, const Eigen::Vector3d& position_m, double yaw_rad) {
  BasePose p;
  p.time_s = time_s;
  p.position_m = position_m;
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  return p;
}

double yaw_of(const BasePose& p) { return travd::pose::heading_rad(p.orientation); }

PoseHistoryConfig config(ExtrapolationMode mode = ExtrapolationMode::kLinear, std::size_t capacity = 8) {
  PoseHistoryConfig c;
  c.capacity = capacity;
  c.max_interpolation_gap_s = 1.5;
  c.max_extrapolation_s = 0.5;
  c.extrapolation = mode;
  return c;
}

// Two samples one second apart: position (0,0,0) -> (2,4,-2), yaw 0 -> 90 deg.
void fill_two(PoseHistory& history) {
  REQUIRE(history.insert(pose_at(1.0, {0, 0, 0}, 0.0)) == InsertResult::kAccepted);
  REQUIRE(history.insert(pose_at(2.0, {2, 4, -2}, 90 * kDeg)) == InsertResult::kAccepted);
}

}  // namespace

TEST_CASE("an empty history has no pose", "[pose_history]") {
  PoseHistory history(config());
  const auto result = history.lookup(1.0);
  CHECK(result.fit == PoseFit::kEmpty);
  CHECK_FALSE(result.has_pose());
  CHECK_FALSE(result.trustworthy());
  CHECK(history.size() == 0);
}

TEST_CASE("between two samples position is linear and orientation slerped", "[pose_history]") {
  PoseHistory history(config());
  fill_two(history);
  const auto result = history.lookup(1.25);
  REQUIRE(result.fit == PoseFit::kInterpolated);
  CHECK(result.trustworthy());
  CHECK(result.pose.time_s == 1.25);
  CHECK(result.pose.position_m.x() == Approx(0.5).margin(1e-12));
  CHECK(result.pose.position_m.y() == Approx(1.0).margin(1e-12));
  CHECK(result.pose.position_m.z() == Approx(-0.5).margin(1e-12));
  CHECK(yaw_of(result.pose) == Approx(22.5 * kDeg).margin(1e-12));
  // Exactly on a sample gives the sample.
  const auto on_sample = history.lookup(2.0);
  REQUIRE(on_sample.fit == PoseFit::kInterpolated);
  CHECK(on_sample.pose.position_m.isApprox(Eigen::Vector3d(2, 4, -2)));
  CHECK(yaw_of(on_sample.pose) == Approx(90 * kDeg).margin(1e-12));
  const auto first = history.lookup(1.0);
  REQUIRE(first.fit == PoseFit::kInterpolated);
  CHECK(first.pose.position_m.norm() == Approx(0.0).margin(1e-15));
}

TEST_CASE("slerp takes the short way even when the quaternions have opposite signs", "[pose_history]") {
  PoseHistory history(config());
  BasePose a = pose_at(0.0, {0, 0, 0}, 170 * kDeg);
  BasePose b = pose_at(1.0, {0, 0, 0}, -170 * kDeg);  // 20 deg further, across +-180
  b.orientation.coeffs() = -b.orientation.coeffs();
  REQUIRE(history.insert(a) == InsertResult::kAccepted);
  REQUIRE(history.insert(b) == InsertResult::kAccepted);
  const auto result = history.lookup(0.5);
  REQUIRE(result.fit == PoseFit::kInterpolated);
  CHECK(std::abs(yaw_of(result.pose)) == Approx(180 * kDeg).margin(1e-9));
  const auto quarter = history.lookup(0.25);
  CHECK(yaw_of(quarter.pose) == Approx(175 * kDeg).margin(1e-9));
}

TEST_CASE("shortly after the newest sample the pose is extrapolated", "[pose_history]") {
  SECTION("linear continues the last motion") {
    PoseHistory history(config(ExtrapolationMode::kLinear));
    fill_two(history);
    const auto result = history.lookup(2.2);
    REQUIRE(result.fit == PoseFit::kExtrapolated);
    CHECK(result.trustworthy());
    CHECK(result.pose.position_m.x() == Approx(2.4).margin(1e-12));
    CHECK(result.pose.position_m.y() == Approx(4.8).margin(1e-12));
    CHECK(result.pose.position_m.z() == Approx(-2.4).margin(1e-12));
    CHECK(yaw_of(result.pose) == Approx(108 * kDeg).margin(1e-12));
  }
  SECTION("hold keeps the newest pose") {
    PoseHistory history(config(ExtrapolationMode::kHold));
    fill_two(history);
    const auto result = history.lookup(2.2);
    REQUIRE(result.fit == PoseFit::kExtrapolated);
    CHECK(result.pose.time_s == 2.2);
    CHECK(result.pose.position_m.isApprox(Eigen::Vector3d(2, 4, -2)));
    CHECK(yaw_of(result.pose) == Approx(90 * kDeg).margin(1e-12));
  }
  SECTION("linear holds when the last two samples are too far apart") {
    PoseHistory history(config(ExtrapolationMode::kLinear));
    REQUIRE(history.insert(pose_at(0.0, {0, 0, 0}, 0.0)) == InsertResult::kAccepted);
    REQUIRE(history.insert(pose_at(2.0, {1, 0, 0}, 0.0)) == InsertResult::kAccepted);
    const auto result = history.lookup(2.4);
    REQUIRE(result.fit == PoseFit::kExtrapolated);
    CHECK(result.pose.position_m.isApprox(Eigen::Vector3d(1, 0, 0)));
  }
  SECTION("a single sample is held") {
    PoseHistory history(config(ExtrapolationMode::kLinear));
    REQUIRE(history.insert(pose_at(3.0, {1, 2, 3}, 0.5)) == InsertResult::kAccepted);
    const auto result = history.lookup(3.1);
    REQUIRE(result.fit == PoseFit::kExtrapolated);
    CHECK(result.pose.position_m.isApprox(Eigen::Vector3d(1, 2, 3)));
    CHECK(yaw_of(result.pose) == Approx(0.5).margin(1e-12));
  }
}

TEST_CASE("outside the limits there is only a best guess, and the fit says why", "[pose_history]") {
  PoseHistory history(config(ExtrapolationMode::kLinear));
  fill_two(history);
  const auto too_new = history.lookup(2.0 + 0.5 + 1e-6);
  CHECK(too_new.fit == PoseFit::kTooNew);
  CHECK_FALSE(too_new.trustworthy());
  CHECK(too_new.has_pose());
  CHECK(too_new.pose.position_m.isApprox(Eigen::Vector3d(2, 4, -2)));
  const auto at_limit = history.lookup(2.5);
  CHECK(at_limit.fit == PoseFit::kExtrapolated);

  const auto too_old = history.lookup(0.999);
  CHECK(too_old.fit == PoseFit::kTooOld);
  CHECK(too_old.pose.time_s == 1.0);

  REQUIRE(history.insert(pose_at(5.0, {10, 0, 0}, 0.0)) == InsertResult::kAccepted);  // 3 s after the last
  const auto near_start = history.lookup(3.0);
  CHECK(near_start.fit == PoseFit::kGapTooLarge);
  CHECK(near_start.pose.time_s == 2.0);
  const auto near_end = history.lookup(4.5);
  CHECK(near_end.fit == PoseFit::kGapTooLarge);
  CHECK(near_end.pose.time_s == 5.0);
  // The older, close pair still interpolates.
  CHECK(history.lookup(1.5).fit == PoseFit::kInterpolated);

  CHECK(history.lookup(std::numeric_limits<double>::quiet_NaN()).fit == PoseFit::kEmpty);
}

TEST_CASE("out-of-order, duplicate and invalid samples are refused and counted", "[pose_history]") {
  PoseHistory history(config());
  fill_two(history);
  CHECK(history.insert(pose_at(1.5, {9, 9, 9}, 0.0)) == InsertResult::kOutOfOrder);
  CHECK(history.insert(pose_at(2.0, {9, 9, 9}, 0.0)) == InsertResult::kDuplicate);
  BasePose nan_position = pose_at(3.0, {0, 0, 0}, 0.0);
  nan_position.position_m.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK(history.insert(nan_position) == InsertResult::kInvalid);
  BasePose zero_quaternion = pose_at(3.0, {0, 0, 0}, 0.0);
  zero_quaternion.orientation.coeffs().setZero();
  CHECK(history.insert(zero_quaternion) == InsertResult::kInvalid);
  BasePose infinite_time = pose_at(std::numeric_limits<double>::infinity(), {0, 0, 0}, 0.0);
  CHECK(history.insert(infinite_time) == InsertResult::kInvalid);

  const auto c = history.counters();
  CHECK(c.inserted == 2);
  CHECK(c.out_of_order == 1);
  CHECK(c.duplicates == 1);
  CHECK(c.invalid == 3);
  CHECK(history.size() == 2);
  // The refused samples changed nothing.
  CHECK(history.lookup(2.0).pose.position_m.isApprox(Eigen::Vector3d(2, 4, -2)));
}

TEST_CASE("inserted quaternions are normalised", "[pose_history]") {
  PoseHistory history(config());
  BasePose p = pose_at(1.0, {0, 0, 0}, 30 * kDeg);
  p.orientation.coeffs() *= 3.0;
  REQUIRE(history.insert(p) == InsertResult::kAccepted);
  CHECK(history.lookup(1.0).pose.orientation.norm() == Approx(1.0).margin(1e-12));
}

TEST_CASE("a full ring forgets the oldest samples", "[pose_history]") {
  PoseHistory history(config(ExtrapolationMode::kLinear, 4));
  for (int k = 0; k < 10; ++k) {
    REQUIRE(history.insert(pose_at(k, {static_cast<double>(k), 0, 0}, 0.0)) == InsertResult::kAccepted);
  }
  CHECK(history.size() == 4);
  CHECK(history.lookup(5.5).fit == PoseFit::kTooOld);
  CHECK(history.lookup(5.5).pose.time_s == 6.0);
  const auto kept = history.lookup(7.25);
  REQUIRE(kept.fit == PoseFit::kInterpolated);
  CHECK(kept.pose.position_m.x() == Approx(7.25).margin(1e-12));
}

TEST_CASE("impossible limits are refused at construction", "[pose_history]") {
  PoseHistoryConfig c;
  c.capacity = 1;
  CHECK_THROWS_AS(PoseHistory(c), std::invalid_argument);
  c = PoseHistoryConfig{};
  c.max_interpolation_gap_s = -1.0;
  CHECK_THROWS_AS(PoseHistory(c), std::invalid_argument);
  c = PoseHistoryConfig{};
  c.max_extrapolation_s = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(PoseHistory(c), std::invalid_argument);
}

// The writer inserts samples on a known path (position (t, 2t, -t), yaw 0.01 t)
// while a reader looks up times near the newest. A torn read (a sample mixed
// from two inserts, or a bracket search over a half-updated ring) would give a
// pose off that path; every trustworthy answer must lie on it exactly.
TEST_CASE("lookups racing inserts never see a torn sample", "[pose_history][concurrency]") {
  PoseHistoryConfig c;
  c.capacity = 2;  // the next insert always overwrites a sample the reader is using
  c.max_interpolation_gap_s = 0.01;
  c.max_extrapolation_s = 0.002;
  PoseHistory history(c);
  constexpr double kStep = 0.001;
  std::atomic<int> published{0};
  std::atomic<bool> stop{false};

  // The writer runs until the reader has finished, so every lookup overlaps it.
  std::thread writer([&] {
    for (int k = 1; !stop.load(std::memory_order_acquire); ++k) {
      const double t = k * kStep;
      (void)history.insert(pose_at(t, {t, 2 * t, -t}, 0.01 * t));
      published.store(k, std::memory_order_release);
    }
  });

  constexpr long kLookups = 60000;
  long on_path = 0, off_path = 0, other = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  for (long n = 0; n < kLookups && std::chrono::steady_clock::now() < deadline;) {
    const int k = published.load(std::memory_order_acquire);
    if (k < 3) continue;
    ++n;
    // Alternate between interpolation (between the last two) and extrapolation.
    const double t = (k - 1) * kStep + ((n % 2 == 0) ? 0.4 : 1.5) * kStep;
    const auto result = history.lookup(t);
    if (!result.trustworthy()) {
      ++other;
      continue;
    }
    const double s = result.pose.time_s;
    const bool ok = s == t && std::abs(result.pose.position_m.x() - s) < 1e-9 &&
                    std::abs(result.pose.position_m.y() - 2 * s) < 1e-9 &&
                    std::abs(result.pose.position_m.z() + s) < 1e-9 &&
                    std::abs(std::remainder(yaw_of(result.pose) - 0.01 * s, 2 * M_PI)) < 1e-9;
    ok ? ++on_path : ++off_path;
  }
  stop.store(true, std::memory_order_release);
  writer.join();
  INFO("on path " << on_path << ", off path " << off_path << ", not trustworthy " << other << ", retries "
                  << history.counters().lookup_retries << ", inserted " << history.counters().inserted);
  CHECK(off_path == 0);
  CHECK(on_path > 1000);
}
