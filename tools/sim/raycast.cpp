#include "sim/raycast.hpp"

#include <algorithm>
#include <cmath>

namespace travd::sim {

bool intersect_floor(const Ray& ray, RayHit& hit) {
  if (ray.direction.z() >= 0.0 || ray.origin_m.z() <= 0.0) return false;
  const double t = -ray.origin_m.z() / ray.direction.z();
  if (!(t < hit.distance_m)) return false;
  hit.distance_m = t;
  hit.normal = Eigen::Vector3d::UnitZ();
  hit.surface = kFloorSurface;
  return true;
}

// Clipping the ray against every half-space (Cyrus-Beck): the ray is inside the
// solid between the last plane it enters and the first plane it leaves.
bool intersect_solid(const Ray& ray, const ConvexSolid& solid, int surface, RayHit& hit) {
  double t_enter = 0.0;
  double t_exit = hit.distance_m;
  int enter_plane = -1;
  for (int i = 0; i < solid.plane_count; ++i) {
    const Plane& plane = solid.planes[static_cast<std::size_t>(i)];
    const double approach = plane.normal.dot(ray.direction);
    const double inside_m = plane.offset_m - plane.normal.dot(ray.origin_m);
    if (std::abs(approach) < 1e-15) {
      if (inside_m < 0.0) return false;  // parallel and outside
      continue;
    }
    const double t = inside_m / approach;
    if (approach < 0.0) {
      if (t > t_enter) {
        t_enter = t;
        enter_plane = i;
      }
    } else {
      t_exit = std::min(t_exit, t);
    }
    if (t_enter > t_exit) return false;
  }
  if (enter_plane < 0 || !(t_enter < hit.distance_m)) return false;
  hit.distance_m = t_enter;
  hit.normal = solid.planes[static_cast<std::size_t>(enter_plane)].normal;
  hit.surface = surface;
  return true;
}

bool intersect_box(const Ray& ray, const Box& box, RayHit& hit) {
  return intersect_solid(ray, solid_from_box(box, SolidKind::kBox, 0), 1, hit);
}

bool intersect_ramp(const Ray& ray, const Ramp& ramp, RayHit& hit) {
  return intersect_solid(ray, solid_from_ramp(ramp, 0), 1, hit);
}

SceneRaycaster::SceneRaycaster(const Scene& scene) : solids_(scene_solids(scene)) {
  candidates_.reserve(solids_.size());
  for (std::size_t i = 0; i < solids_.size(); ++i) candidates_.push_back(static_cast<int>(i));
}

void SceneRaycaster::prepare_view(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& forward,
                                  double max_distance_m) {
  candidates_.clear();
  for (std::size_t i = 0; i < solids_.size(); ++i) {
    const ConvexSolid& s = solids_[i];
    const Eigen::Vector3d nearest_point = origin_m.cwiseMax(s.bounds_min_m).cwiseMin(s.bounds_max_m);
    if ((nearest_point - origin_m).norm() > max_distance_m) continue;
    // Farthest corner along forward: the box is behind the camera if even it is.
    double ahead_m = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      ahead_m += forward[axis] * ((forward[axis] > 0.0 ? s.bounds_max_m[axis] : s.bounds_min_m[axis]) -
                                  origin_m[axis]);
    }
    if (ahead_m <= 0.0) continue;
    candidates_.push_back(static_cast<int>(i));
  }
}

RayHit SceneRaycaster::nearest(const Ray& ray, double max_distance_m) const {
  RayHit hit;
  hit.distance_m = max_distance_m;
  intersect_floor(ray, hit);
  for (const int i : candidates_) intersect_solid(ray, solids_[static_cast<std::size_t>(i)], i + 1, hit);
  if (!hit.hit()) hit.distance_m = std::numeric_limits<double>::infinity();
  return hit;
}

}  // namespace travd::sim
