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

namespace {

// Slab test for axis-aligned solids; inverse_direction is 1 / ray.direction
// per axis (infinite where the direction has a zero component).
bool intersect_aligned(const Ray& ray, const Eigen::Vector3d& inverse_direction, const ConvexSolid& solid,
                       int surface, RayHit& hit) {
  double t_enter = 0.0;
  double t_exit = hit.distance_m;
  int enter_axis = -1;
  double enter_sign = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    const double o = ray.origin_m[axis];
    const double lo = solid.bounds_min_m[axis];
    const double hi = solid.bounds_max_m[axis];
    if (ray.direction[axis] == 0.0) {
      if (o < lo || o > hi) return false;
      continue;
    }
    const double inv = inverse_direction[axis];
    const bool forward = inv > 0.0;
    const double t_near = ((forward ? lo : hi) - o) * inv;
    const double t_far = ((forward ? hi : lo) - o) * inv;
    if (t_near > t_enter) {
      t_enter = t_near;
      enter_axis = axis;
      enter_sign = forward ? -1.0 : 1.0;
    }
    t_exit = std::min(t_exit, t_far);
    if (t_enter > t_exit) return false;
  }
  if (enter_axis < 0 || !(t_enter < hit.distance_m)) return false;
  hit.distance_m = t_enter;
  hit.normal = enter_sign * Eigen::Vector3d::Unit(enter_axis);
  hit.surface = surface;
  return true;
}

// Whether the ray's segment [0, t_max_m] meets the solid's bounding box at all
// (a start inside it counts).
bool meets_bounds(const Ray& ray, const Eigen::Vector3d& inverse_direction, const ConvexSolid& solid,
                  double t_max_m) {
  double t_enter = 0.0;
  double t_exit = t_max_m;
  for (int axis = 0; axis < 3; ++axis) {
    const double o = ray.origin_m[axis];
    const double lo = solid.bounds_min_m[axis];
    const double hi = solid.bounds_max_m[axis];
    if (ray.direction[axis] == 0.0) {
      if (o < lo || o > hi) return false;
      continue;
    }
    const double a = (lo - o) * inverse_direction[axis];
    const double b = (hi - o) * inverse_direction[axis];
    t_enter = std::max(t_enter, std::min(a, b));
    t_exit = std::min(t_exit, std::max(a, b));
    if (t_enter > t_exit) return false;
  }
  return true;
}

}  // namespace

bool intersect_box(const Ray& ray, const Box& box, RayHit& hit) {
  return intersect_aligned(ray, ray.direction.cwiseInverse(), solid_from_box(box, SolidKind::kBox, 0), 1, hit);
}

bool intersect_ramp(const Ray& ray, const Ramp& ramp, RayHit& hit) {
  return intersect_solid(ray, solid_from_ramp(ramp, 0), 1, hit);
}

SceneRaycaster::SceneRaycaster(const Scene& scene) : solids_(scene_solids(scene)) {
  candidates_.reserve(solids_.size());
  for (std::size_t i = 0; i < solids_.size(); ++i) candidates_.push_back(Candidate{0.0, static_cast<int>(i)});
}

void SceneRaycaster::prepare_view(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& forward,
                                  double max_distance_m) {
  candidates_.clear();
  for (std::size_t i = 0; i < solids_.size(); ++i) {
    const ConvexSolid& s = solids_[i];
    const Eigen::Vector3d nearest_point = origin_m.cwiseMax(s.bounds_min_m).cwiseMin(s.bounds_max_m);
    const double distance_m = (nearest_point - origin_m).norm();
    if (distance_m > max_distance_m) continue;
    // Farthest corner along forward: the box is behind the camera if even it is.
    double ahead_m = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      ahead_m += forward[axis] * ((forward[axis] > 0.0 ? s.bounds_max_m[axis] : s.bounds_min_m[axis]) -
                                  origin_m[axis]);
    }
    if (ahead_m <= 0.0) continue;
    candidates_.push_back(Candidate{distance_m, static_cast<int>(i)});
  }
  std::sort(candidates_.begin(), candidates_.end(),
            [](const Candidate& a, const Candidate& b) { return a.bounds_distance_m < b.bounds_distance_m; });
  view_origin_m_ = origin_m;
}

RayHit SceneRaycaster::nearest(const Ray& ray, double max_distance_m) const {
  RayHit hit;
  hit.distance_m = max_distance_m;
  intersect_floor(ray, hit);
  const Eigen::Vector3d inverse_direction = ray.direction.cwiseInverse();
  // The bounding-box distances hold for rays from the view origin only.
  const bool from_view_origin = ray.origin_m == view_origin_m_;
  for (const Candidate& c : candidates_) {
    if (from_view_origin && c.bounds_distance_m >= hit.distance_m) break;
    const ConvexSolid& solid = solids_[static_cast<std::size_t>(c.solid)];
    if (solid.kind == SolidKind::kRamp) {
      // The bounding box is a cheap reject before the six general planes.
      if (!meets_bounds(ray, inverse_direction, solid, hit.distance_m)) continue;
      intersect_solid(ray, solid, c.solid + 1, hit);
    } else {
      intersect_aligned(ray, inverse_direction, solid, c.solid + 1, hit);
    }
  }
  if (!hit.hit()) hit.distance_m = std::numeric_limits<double>::infinity();
  return hit;
}

}  // namespace travd::sim
