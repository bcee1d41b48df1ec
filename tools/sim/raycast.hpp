// Exact ray casting against the simulator's scene: the floor plane and convex
// solids (boxes, ramps, overhangs), each hit reported with its distance along
// the ray and the outward unit normal of the surface that was hit.
//
// Contract: ray directions are unit vectors, so distances are metres along the
// ray. Only surfaces entered from outside are hit (a ray starting inside a
// solid does not see that solid; the floor is seen from above only). On an edge
// the face entered last wins, which is the face whose plane the hit lies on.
// No allocation after construction; a SceneRaycaster is read-only while casting,
// prepare_view() is the only mutation (the per-frame candidate list).
#pragma once

#include <limits>
#include <vector>

#include "sim/scene.hpp"

namespace travd::sim {

struct Ray {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // unit
};

// Surface id of a hit: kNoSurface, kFloorSurface, or 1 + index into the solids.
inline constexpr int kNoSurface = -1;
inline constexpr int kFloorSurface = 0;

struct RayHit {
  double distance_m = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int surface = kNoSurface;
  [[nodiscard]] bool hit() const { return surface != kNoSurface; }
};

// Each returns true and overwrites hit when the primitive is hit at a distance
// in (0, hit.distance_m); otherwise leaves hit untouched. Callers start with a
// default RayHit (infinite distance) or with a maximum range in distance_m.
bool intersect_floor(const Ray& ray, RayHit& hit);
bool intersect_solid(const Ray& ray, const ConvexSolid& solid, int surface, RayHit& hit);
bool intersect_box(const Ray& ray, const Box& box, RayHit& hit);  // slab test, as used for scenes
bool intersect_ramp(const Ray& ray, const Ramp& ramp, RayHit& hit);

class SceneRaycaster {
 public:
  // Validates the scene (throws InputError on a degenerate primitive).
  explicit SceneRaycaster(const Scene& scene);

  // Limits the following casts to solids that may be hit within max_distance_m
  // of origin_m by rays pointing into the half-space in front of it (forward·d > 0).
  // A solid left out could only be hit farther than max_distance_m, so nearest()
  // stays exact for every hit it reports. The candidates are sorted by the
  // distance of their bounding box from origin_m, so that a cast from origin_m
  // stops at the first box farther than its nearest hit so far.
  void prepare_view(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& forward, double max_distance_m);

  // Nearest hit closer than max_distance_m, or a hit with surface == kNoSurface.
  [[nodiscard]] RayHit nearest(const Ray& ray,
                               double max_distance_m = std::numeric_limits<double>::infinity()) const;

  [[nodiscard]] const std::vector<ConvexSolid>& solids() const { return solids_; }
  [[nodiscard]] std::size_t candidate_count() const { return candidates_.size(); }

 private:
  struct Candidate {
    double bounds_distance_m;  // from the view origin to the solid's bounding box
    int solid;
  };
  std::vector<ConvexSolid> solids_;
  std::vector<Candidate> candidates_;
  Eigen::Vector3d view_origin_m_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

}  // namespace travd::sim
