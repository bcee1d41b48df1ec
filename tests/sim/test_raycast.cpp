// Ray casting against the simulator's primitives: distances and normals
// compared with values worked out by hand from the geometry.
#include <catch2/catch.hpp>

#include <cmath>

#include "sim/random.hpp"
#include "sim/raycast.hpp"

using travd::sim::Box;
using travd::sim::intersect_box;
using travd::sim::intersect_floor;
using travd::sim::intersect_ramp;
using travd::sim::Ramp;
using travd::sim::RampAxis;
using travd::sim::Ray;
using travd::sim::RayHit;

namespace {

Ray ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  return Ray{origin, direction.normalized()};
}

void check_normal(const RayHit& hit, const Eigen::Vector3d& expected) {
  const Eigen::Vector3d e = expected.normalized();
  CHECK(hit.normal.x() == Approx(e.x()).margin(1e-12));
  CHECK(hit.normal.y() == Approx(e.y()).margin(1e-12));
  CHECK(hit.normal.z() == Approx(e.z()).margin(1e-12));
}

}  // namespace

TEST_CASE("sim floor: hit from above at the analytic distance, never from below", "[sim][raycast]") {
  RayHit hit;
  REQUIRE(intersect_floor(ray({0, 0, 1}, {1, 0, -1}), hit));
  CHECK(hit.distance_m == Approx(std::sqrt(2.0)));
  check_normal(hit, {0, 0, 1});

  RayHit up;
  CHECK_FALSE(intersect_floor(ray({0, 0, 1}, {1, 0, 0.2}), up));
  CHECK_FALSE(intersect_floor(ray({0, 0, 1}, {1, 0, 0}), up));
  CHECK_FALSE(up.hit());
  // A hit farther than the current nearest one is not taken.
  RayHit near;
  near.distance_m = 1.0;
  CHECK_FALSE(intersect_floor(ray({0, 0, 1}, {1, 0, -1}), near));
}

TEST_CASE("sim box: each face hit with its outward normal", "[sim][raycast]") {
  const Box box{{1.0, -0.5, 0.0}, {2.0, 0.5, 1.0}};
  SECTION("front face along +x") {
    RayHit hit;
    REQUIRE(intersect_box(ray({0, 0, 0.5}, {1, 0, 0}), box, hit));
    CHECK(hit.distance_m == Approx(1.0));
    check_normal(hit, {-1, 0, 0});
  }
  SECTION("top from above") {
    RayHit hit;
    REQUIRE(intersect_box(ray({1.5, 0, 3}, {0, 0, -1}), box, hit));
    CHECK(hit.distance_m == Approx(2.0));
    check_normal(hit, {0, 0, 1});
  }
  SECTION("oblique ray into the front face") {
    // From (0, 0.2, 0.3) along (1, 0.1, 0): reaches x = 1 at y = 0.3.
    RayHit hit;
    REQUIRE(intersect_box(ray({0, 0.2, 0.3}, {1, 0.1, 0}), box, hit));
    CHECK(hit.distance_m == Approx(std::sqrt(1.0 + 0.01)));
    check_normal(hit, {-1, 0, 0});
  }
  SECTION("oblique ray into the side face") {
    // From (1.5, -2, 0.5) along (0.25, 1, 0): reaches y = -0.5 at x = 1.875.
    RayHit hit;
    REQUIRE(intersect_box(ray({1.5, -2, 0.5}, {0.25, 1, 0}), box, hit));
    CHECK(hit.distance_m == Approx(1.5 * std::sqrt(1.0 + 0.0625)));
    check_normal(hit, {0, -1, 0});
  }
  SECTION("misses: beside, pointing away, starting inside") {
    RayHit hit;
    CHECK_FALSE(intersect_box(ray({0, 0.6, 0.5}, {1, 0, 0}), box, hit));
    CHECK_FALSE(intersect_box(ray({0, 0, 0.5}, {-1, 0, 0}), box, hit));
    CHECK_FALSE(intersect_box(ray({1.5, 0, 0.5}, {1, 0, 0}), box, hit));
    CHECK_FALSE(hit.hit());
  }
}

TEST_CASE("sim ramp along x: top, high end and side", "[sim][raycast]") {
  // Footprint [1, 3] x [-1, 1], rising from 0 to 0.5: z = 0.25 (x - 1).
  const Ramp ramp{{1.0, -1.0}, {3.0, 1.0}, 0.0, 0.5, RampAxis::kX};
  const Eigen::Vector3d top_normal(-0.25, 0.0, 1.0);
  SECTION("straight down onto the top") {
    RayHit hit;
    REQUIRE(intersect_ramp(ray({2, 0, 2}, {0, 0, -1}), ramp, hit));
    CHECK(hit.distance_m == Approx(2.0 - 0.25));
    check_normal(hit, top_normal);
  }
  SECTION("horizontal at 0.3 m meets the rising top at x = 2.2") {
    RayHit hit;
    REQUIRE(intersect_ramp(ray({0, 0, 0.3}, {1, 0, 0}), ramp, hit));
    CHECK(hit.distance_m == Approx(2.2));
    check_normal(hit, top_normal);
  }
  SECTION("from behind into the 0.5 m high end") {
    RayHit hit;
    REQUIRE(intersect_ramp(ray({5, 0, 0.3}, {-1, 0, 0}), ramp, hit));
    CHECK(hit.distance_m == Approx(2.0));
    check_normal(hit, {1, 0, 0});
  }
  SECTION("into the side below the top, past it above") {
    RayHit hit;
    REQUIRE(intersect_ramp(ray({2, -3, 0.1}, {0, 1, 0}), ramp, hit));
    CHECK(hit.distance_m == Approx(2.0));
    check_normal(hit, {0, -1, 0});
    RayHit above;
    CHECK_FALSE(intersect_ramp(ray({2, -3, 0.3}, {0, 1, 0}), ramp, above));
  }
}

TEST_CASE("sim ramp along y, descending", "[sim][raycast]") {
  // Footprint [0, 1] x [0, 2], 0.4 m at y = 0 down to 0 at y = 2: z = 0.4 - 0.2 y.
  const Ramp ramp{{0.0, 0.0}, {1.0, 2.0}, 0.4, 0.0, RampAxis::kY};
  RayHit hit;
  REQUIRE(intersect_ramp(ray({0.5, 1.0, 1.0}, {0, 0, -1}), ramp, hit));
  CHECK(hit.distance_m == Approx(0.8));
  check_normal(hit, {0.0, 0.2, 1.0});
  RayHit front;
  REQUIRE(intersect_ramp(ray({0.5, -1.0, 0.2}, {0, 1, 0}), ramp, front));
  CHECK(front.distance_m == Approx(1.0));
  check_normal(front, {0, -1, 0});
}

TEST_CASE("sim scene: the nearest surface wins; overhangs are hit from below", "[sim][raycast]") {
  travd::sim::Scene scene;
  scene.name = "test";
  scene.boxes.push_back(Box{{2.0, -1.0, 0.0}, {2.5, 1.0, 0.5}});
  scene.overhangs.push_back(Box{{0.5, -1.0, 0.6}, {1.5, 1.0, 0.7}});
  travd::sim::SceneRaycaster caster(scene);

  // Downwards at 45 deg from 0.4 m: the floor at 0.4 m ahead, before the box.
  RayHit floor_hit = caster.nearest(ray({0, 0, 0.4}, {1, 0, -1}));
  CHECK(floor_hit.surface == travd::sim::kFloorSurface);
  CHECK(floor_hit.distance_m == Approx(0.4 * std::sqrt(2.0)));
  // Level at 0.3 m: the box front, 2 m ahead.
  RayHit box_hit = caster.nearest(ray({0, 0, 0.3}, {1, 0, 0}));
  CHECK(box_hit.surface == 1);
  CHECK(box_hit.distance_m == Approx(2.0));
  // Up from under the overhang.
  RayHit ceiling = caster.nearest(ray({1.0, 0, 0.2}, {0, 0, 1}));
  CHECK(ceiling.surface == 2);
  CHECK(ceiling.distance_m == Approx(0.4));
  check_normal(ceiling, {0, 0, -1});
  // Nothing up there from the side of it, and nothing past the range limit.
  CHECK_FALSE(caster.nearest(ray({3, 0, 0.2}, {0, 0, 1})).hit());
  CHECK_FALSE(caster.nearest(ray({0, 0, 0.3}, {1, 0, 0}), 1.5).hit());
}

TEST_CASE("sim scene: per-view culling never changes a hit within range", "[sim][raycast]") {
  travd::sim::Scene scene;
  scene.name = "culling";
  for (int i = 0; i < 6; ++i) {
    const double x = -3.0 + 1.2 * i;
    scene.boxes.push_back(Box{{x, 0.5, 0.0}, {x + 0.5, 1.0, 0.2 + 0.1 * i}});
  }
  scene.ramps.push_back(Ramp{{1.0, -1.5}, {2.0, -0.5}, 0.0, 0.3, RampAxis::kX});
  travd::sim::SceneRaycaster full(scene);
  travd::sim::SceneRaycaster culled(scene);
  const Eigen::Vector3d origin(0, 0, 0.5);
  const Eigen::Vector3d forward(1, 0, 0);
  const double range_m = 2.5;
  culled.prepare_view(origin, forward, range_m);
  CHECK(culled.candidate_count() < full.candidate_count());  // the boxes behind are dropped

  travd::sim::SimRandom rng(7);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d d(rng.uniform01(), 2.0 * rng.uniform01() - 1.0, -rng.uniform01());
    if (d.dot(forward) <= 0.0) continue;
    const Ray r = ray(origin, d);
    const RayHit a = full.nearest(r, range_m);
    const RayHit b = culled.nearest(r, range_m);
    REQUIRE(a.surface == b.surface);
    if (a.hit()) {
      ++hits;
      CHECK(a.distance_m == b.distance_m);
    }
  }
  CHECK(hits > 1000);
}

TEST_CASE("sim scene: degenerate primitives are refused", "[sim][raycast]") {
  travd::sim::Scene scene;
  scene.name = "bad";
  scene.boxes.push_back(Box{{0, 0, 0}, {1, 0, 1}});
  CHECK_THROWS_WITH(travd::sim::SceneRaycaster(scene), Catch::Contains("scene 'bad'") && Catch::Contains("box 0"));
  travd::sim::Scene floating;
  floating.name = "floating";
  floating.overhangs.push_back(Box{{0, 0, 0}, {1, 1, 1}});
  CHECK_THROWS_WITH(travd::sim::SceneRaycaster(floating), Catch::Contains("above the floor"));
  travd::sim::Scene flat;
  flat.name = "flat";
  flat.ramps.push_back(Ramp{{0, 0}, {1, 1}, 0.0, 0.0, RampAxis::kX});
  CHECK_THROWS_WITH(travd::sim::SceneRaycaster(flat), Catch::Contains("ramp 0"));
}

TEST_CASE("sim box: the slab test agrees with general half-space clipping", "[sim][raycast]") {
  const Box box{{-0.3, 0.2, 0.1}, {0.4, 0.9, 0.6}};
  const travd::sim::ConvexSolid solid = travd::sim::solid_from_box(box, travd::sim::SolidKind::kBox, 0);
  travd::sim::SimRandom rng(3);
  int hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d o(4.0 * rng.uniform01() - 2.0, 4.0 * rng.uniform01() - 2.0, 2.0 * rng.uniform01());
    const Eigen::Vector3d target(rng.uniform01() - 0.4, rng.uniform01() + 0.05, rng.uniform01());
    const Ray r = ray(o, target - o);
    RayHit slab, clip;
    const bool a = intersect_box(r, box, slab);
    const bool b = travd::sim::intersect_solid(r, solid, 1, clip);
    REQUIRE(a == b);
    if (a) {
      ++hits;
      CHECK(slab.distance_m == Approx(clip.distance_m).margin(1e-12));
      CHECK((slab.normal - clip.normal).norm() < 1e-12);
    }
  }
  CHECK(hits > 1000);
}
