// Seeded random scenes for the simulator (issue 9): scenes the method was not
// tuned on, with a turning drive that observes them.
//
// The robot drives on a base slab, base_z_m above the infinite floor, so that
// ditches and stairs down can be cut into it (the scene model has no holes;
// the slab is a set of boxes around the holes). On the slab, outside a free
// corridor around the drive, the generator places objects of every kind:
//   box          a block 15-80 cm high
//   curb         a long low box 5-20 cm high
//   ramp         5-30 deg up to a landing
//   ditch        a trench 5 cm to base_z_m deep
//   stairs_up    2-4 steps of 8-18 cm up to a landing
//   stairs_down  2-3 steps of 10-18 cm down into a sunken area
//   table        a top 0.7-0.9 m up on four legs (the robot fits under it)
//   counter      a solid block with a flat top 0.7-0.9 m up
//   narrow_gap   two walls with a 12-35 cm gap between them
//   low_niche    a recess over a bench in a wall block, 25-45 cm clearance
//                (too low to enter); its ceiling is above the camera, the
//                only way a camera looking down can see it (see scenes.hpp)
//   rough_floor  a patch of tiles 0.5-2 cm high, laid like bricks
// Footprints keep kObjectGapM apart and kCorridorHalfWidthM from the drive, so
// each object's truth is its own and the drive stays on free slab. The ground
// truth is the simulator's usual one (the paper's rules on the exact surfaces).
//
// Contract: a pure function of the seed (SimRandom is platform independent);
// the same seed gives the same scene and drive, bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/scenes.hpp"

namespace travd::sim {

enum class ObjectKind {
  kBox, kCurb, kRamp, kDitch, kStairsUp, kStairsDown, kTable, kCounter, kNarrowGap, kLowNiche, kRoughFloor
};
inline constexpr int kObjectKindCount = 11;
const char* object_kind_name(ObjectKind kind);

inline constexpr double kCorridorHalfWidthM = 0.45;  // free around the drive: robot, step radius, a cell
inline constexpr double kObjectGapM = 0.30;

// An object's x-y footprint (everything it adds or cuts away lies inside it).
struct PlacedObject {
  ObjectKind kind = ObjectKind::kBox;
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_xy_m = Eigen::Vector2d::Zero();
};

struct RandomScene {
  SceneSetup setup;
  std::vector<PlacedObject> objects;
  double base_z_m = 0.0;               // top of the slab the robot drives on
  std::vector<Eigen::Vector2d> drive;  // robot position at every default frame
};

RandomScene make_random_scene(std::uint64_t seed);

}  // namespace travd::sim
