// The robot's recent path kept for the snapshot picture: bounded, oldest
// first, thinned to one point per min_step, no allocation once built.
#include <catch2/catch.hpp>
#include <cmath>

#include "daemon/pose_trail.hpp"
#include "support/counting_allocator.hpp"

using travd::daemon::PoseTrail;

TEST_CASE("pose trail: keeps the newest positions, oldest first, one per step", "[daemon][pose_trail]") {
  PoseTrail trail(4, 0.04);
  CHECK(trail.points().empty());
  trail.add(0.0, 0.0);
  trail.add(0.01, 0.0);  // closer than a step to the last one: not kept
  trail.add(NAN, 0.0);   // not finite: not kept
  CHECK(trail.size() == 1);
  for (int i = 1; i <= 5; ++i) trail.add(0.1 * i, 0.0);
  REQUIRE(trail.size() == 4);
  CHECK(trail.capacity() == 4);
  const auto points = trail.points();
  REQUIRE(points.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(points[i][0] == Approx(0.1 * static_cast<double>(i + 2)));
}

TEST_CASE("pose trail: add() never allocates, also when the ring wraps", "[daemon][pose_trail]") {
  PoseTrail trail(512, 0.04);
  const long before = travd::test::allocation_count();
  for (int i = 0; i < 2000; ++i) trail.add(0.05 * i, std::sin(0.01 * i));
  CHECK(travd::test::allocation_count() == before);
  CHECK(trail.size() == 512);
}
