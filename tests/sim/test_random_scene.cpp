// The seeded random scene generator: determinism, variety, every kind of
// object, and a drive that stays on free, traversable ground.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>

#include "sim/ground_truth.hpp"
#include "sim/random_scene.hpp"
#include "sim/raycast.hpp"

using travd::sim::Box;
using travd::sim::make_random_scene;
using travd::sim::ObjectKind;
using travd::sim::RandomScene;

namespace {

bool same_box(const Box& a, const Box& b) { return a.min_m == b.min_m && a.max_m == b.max_m; }

bool same_scene(const RandomScene& a, const RandomScene& b) {
  const auto& sa = a.setup.scene;
  const auto& sb = b.setup.scene;
  if (sa.boxes.size() != sb.boxes.size() || sa.ramps.size() != sb.ramps.size() ||
      sa.overhangs.size() != sb.overhangs.size() || a.drive.size() != b.drive.size()) {
    return false;
  }
  for (std::size_t i = 0; i < sa.boxes.size(); ++i) {
    if (!same_box(sa.boxes[i], sb.boxes[i])) return false;
  }
  for (std::size_t i = 0; i < sa.overhangs.size(); ++i) {
    if (!same_box(sa.overhangs[i], sb.overhangs[i])) return false;
  }
  for (std::size_t i = 0; i < sa.ramps.size(); ++i) {
    const auto& ra = sa.ramps[i];
    const auto& rb = sb.ramps[i];
    if (ra.min_xy_m != rb.min_xy_m || ra.max_xy_m != rb.max_xy_m || ra.start_height_m != rb.start_height_m ||
        ra.end_height_m != rb.end_height_m || ra.axis != rb.axis) {
      return false;
    }
  }
  for (std::size_t i = 0; i < a.drive.size(); ++i) {
    if (a.drive[i] != b.drive[i]) return false;
  }
  return a.setup.trajectory.camera_height_m == b.setup.trajectory.camera_height_m &&
         a.setup.trajectory.camera_pitch_down_deg == b.setup.trajectory.camera_pitch_down_deg;
}

// Points of the robot's footprint (radius 0.25 m) around a drive position.
std::array<Eigen::Vector2d, 9> footprint(const Eigen::Vector2d& centre) {
  std::array<Eigen::Vector2d, 9> points;
  points[0] = centre;
  for (int k = 0; k < 8; ++k) {
    const double a = k * std::numbers::pi / 4.0;
    points[static_cast<std::size_t>(k) + 1] = centre + 0.25 * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return points;
}

}  // namespace

TEST_CASE("random scene: the same seed gives the same scene and drive", "[sim][random_scene]") {
  for (const std::uint64_t seed : {1u, 7u, 123456789u}) {
    CHECK(same_scene(make_random_scene(seed), make_random_scene(seed)));
  }
}

TEST_CASE("random scene: different seeds give different scenes", "[sim][random_scene]") {
  std::vector<RandomScene> scenes;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) scenes.push_back(make_random_scene(seed));
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    for (std::size_t j = i + 1; j < scenes.size(); ++j) CHECK_FALSE(same_scene(scenes[i], scenes[j]));
  }
}

TEST_CASE("random scene: every kind of object appears across seeds, and the drive turns", "[sim][random_scene]") {
  std::array<int, travd::sim::kObjectKindCount> count{};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const RandomScene r = make_random_scene(seed);
    CHECK(r.objects.size() >= 6);
    for (const auto& o : r.objects) ++count[static_cast<std::size_t>(o.kind)];
    // At least 30 deg of heading change over the drive (not a straight line).
    double turned_deg = 0.0;
    for (const auto& segment : r.setup.trajectory.segments) {
      turned_deg += std::abs(segment.turn_rate_deg_s) * segment.duration_s;
    }
    CHECK(turned_deg >= 30.0);
  }
  for (int k = 0; k < travd::sim::kObjectKindCount; ++k) {
    INFO(travd::sim::object_kind_name(static_cast<ObjectKind>(k)));
    CHECK(count[static_cast<std::size_t>(k)] >= 2);
  }
}

TEST_CASE("random scene: the drive stays on free slab, traversable in the ground truth", "[sim][random_scene]") {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    INFO("seed " << seed);
    const RandomScene r = make_random_scene(seed);
    travd::sim::SceneRaycaster caster(r.setup.scene);
    // Looking straight down from 2 m above the slab onto the robot's footprint:
    // the slab top, nothing above it (no object, no table, no hole).
    std::size_t blocked = 0;
    for (std::size_t f = 0; f < r.drive.size(); f += 5) {
      for (const Eigen::Vector2d& p : footprint(r.drive[f])) {
        travd::sim::Ray ray;
        ray.origin_m = Eigen::Vector3d(p.x(), p.y(), r.base_z_m + 2.0);
        ray.direction = -Eigen::Vector3d::UnitZ();
        const travd::sim::RayHit hit = caster.nearest(ray);
        blocked += (hit.hit() && std::abs(hit.distance_m - 2.0) < 1e-9) ? 0u : 1u;
      }
    }
    CHECK(blocked == 0);

    // The truth, by the paper's rules, over the drive: traversable under the robot.
    travd::sim::SampleRegion region{r.drive.front(), r.drive.front()};
    for (const auto& q : r.drive) {
      region.min_xy_m = region.min_xy_m.cwiseMin(q);
      region.max_xy_m = region.max_xy_m.cwiseMax(q);
    }
    region.min_xy_m.array() -= 0.6;
    region.max_xy_m.array() += 0.6;
    const travd::sim::GroundTruth truth = travd::sim::compute_ground_truth(r.setup.scene, region, {});
    std::size_t not_traversable = 0, checked = 0;
    for (std::size_t f = 0; f < r.drive.size(); f += 5) {
      for (const Eigen::Vector2d& p : footprint(r.drive[f])) {
        const auto* label = truth.find(static_cast<std::int32_t>(std::floor(p.x() / 0.04)),
                                       static_cast<std::int32_t>(std::floor(p.y() / 0.04)));
        ++checked;
        not_traversable += (label && label->label == travd::Traversability::kTraversable) ? 0u : 1u;
      }
    }
    CHECK(checked > 500);
    CHECK(not_traversable == 0);
  }
}

TEST_CASE("random scene: objects stay clear of the drive and of each other", "[sim][random_scene]") {
  std::size_t too_close = 0, overlapping = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const RandomScene r = make_random_scene(seed);
    for (std::size_t i = 0; i < r.objects.size(); ++i) {
      const auto& a = r.objects[i];
      for (const auto& q : r.drive) {
        const Eigen::Vector2d nearest = q.cwiseMax(a.min_xy_m).cwiseMin(a.max_xy_m);
        too_close += (q - nearest).norm() >= travd::sim::kCorridorHalfWidthM ? 0u : 1u;
      }
      for (std::size_t j = i + 1; j < r.objects.size(); ++j) {
        const auto& b = r.objects[j];
        const bool apart = (a.max_xy_m.array() + travd::sim::kObjectGapM <= b.min_xy_m.array()).any() ||
                           (b.max_xy_m.array() + travd::sim::kObjectGapM <= a.min_xy_m.array()).any();
        overlapping += apart ? 0u : 1u;
      }
    }
  }
  CHECK(too_close == 0);
  CHECK(overlapping == 0);
}
