// Scene model of the depth-camera simulator: a floor and a few solids with
// exactly known geometry, so that both the depth images and the ground-truth
// traversability can be derived from the same description.
//
// Contract: world frame, z up, metres. The ground plane is z = 0 (infinite).
// Every solid is convex and closed; solids may touch or overlap (a run of steps,
// a platform running into a wall): the surface of the scene is the boundary of
// their union with the floor, which is what the ray caster and the ground-truth
// sampler both see. Scenes are validated on construction of a SceneSolids;
// degenerate primitives throw InputError naming the scene and the primitive.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace travd::sim {

// Axis-aligned box standing on (or floating above) the floor: steps, blocks, walls.
struct Box {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};

enum class RampAxis { kX, kY };

// A wedge on the floor: rectangular footprint, vertical sides, flat bottom at
// z = 0 and a top surface rising linearly from start_height_m (at the footprint's
// minimum along axis) to end_height_m (at its maximum).
struct Ramp {
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_xy_m = Eigen::Vector2d::Zero();
  double start_height_m = 0.0;
  double end_height_m = 0.0;
  RampAxis axis = RampAxis::kX;
};

struct Scene {
  std::string name;
  std::vector<Box> boxes;
  std::vector<Ramp> ramps;
  // Boxes whose bottom is above the floor (table tops, niche ceilings). Kept
  // apart from boxes because their bottom face is a visible surface.
  std::vector<Box> overhangs;
};

// A plane n.p = offset_m with unit outward normal n; the solid is n.p <= offset_m.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;
};

enum class SolidKind { kBox, kRamp, kOverhang };

// A primitive as the intersection of at most six half-spaces, the common form
// used by ray casting and by the inside test of the ground-truth sampler.
struct ConvexSolid {
  SolidKind kind = SolidKind::kBox;
  int source_index = 0;  // index into the Scene vector of its kind
  std::array<Plane, 6> planes{};
  int plane_count = 0;
  Eigen::Vector3d bounds_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max_m = Eigen::Vector3d::Zero();

  // Closed inside test, with tolerance (positive = more generous).
  [[nodiscard]] bool contains(const Eigen::Vector3d& p_m, double tolerance_m = 0.0) const;
};

ConvexSolid solid_from_box(const Box& box, SolidKind kind, int source_index);
ConvexSolid solid_from_ramp(const Ramp& ramp, int source_index);

// Height of the ramp's top surface at a point of its footprint.
double ramp_height_at(const Ramp& ramp, const Eigen::Vector2d& xy_m);

// All solids of a validated scene, in the order boxes, ramps, overhangs.
std::vector<ConvexSolid> scene_solids(const Scene& scene);

// True when p lies in (or on) any solid, or below the floor.
bool scene_contains(const std::vector<ConvexSolid>& solids, const Eigen::Vector3d& p_m);

}  // namespace travd::sim
