#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace travd::sim {
namespace {

std::string where(const Scene& scene) { return "scene '" + scene.name + "'"; }

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void add_plane(ConvexSolid& solid, const Eigen::Vector3d& normal, const Eigen::Vector3d& point_on_plane) {
  const Eigen::Vector3d n = normal.normalized();
  solid.planes[static_cast<std::size_t>(solid.plane_count++)] = Plane{n, n.dot(point_on_plane)};
}

void check_box(const Scene& scene, const Box& box, const char* kind, std::size_t index) {
  if (!finite(box.min_m) || !finite(box.max_m) || (box.max_m.array() <= box.min_m.array()).any()) {
    throw InputError(where(scene), std::string(kind) + " " + std::to_string(index) +
                                       ": needs finite min < max on every axis");
  }
  if (box.min_m.z() < 0.0) {
    throw InputError(where(scene), std::string(kind) + " " + std::to_string(index) + ": reaches below the floor");
  }
}

}  // namespace

bool ConvexSolid::contains(const Eigen::Vector3d& p_m, double tolerance_m) const {
  for (int i = 0; i < plane_count; ++i) {
    const Plane& plane = planes[static_cast<std::size_t>(i)];
    if (plane.normal.dot(p_m) > plane.offset_m + tolerance_m) return false;
  }
  return true;
}

ConvexSolid solid_from_box(const Box& box, SolidKind kind, int source_index) {
  ConvexSolid solid;
  solid.kind = kind;
  solid.source_index = source_index;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
    add_plane(solid, -e, box.min_m);
    add_plane(solid, e, box.max_m);
  }
  solid.bounds_min_m = box.min_m;
  solid.bounds_max_m = box.max_m;
  return solid;
}

ConvexSolid solid_from_ramp(const Ramp& ramp, int source_index) {
  ConvexSolid solid;
  solid.kind = SolidKind::kRamp;
  solid.source_index = source_index;
  const Eigen::Vector3d lo(ramp.min_xy_m.x(), ramp.min_xy_m.y(), 0.0);
  const Eigen::Vector3d hi(ramp.max_xy_m.x(), ramp.max_xy_m.y(), 0.0);
  add_plane(solid, -Eigen::Vector3d::UnitX(), lo);
  add_plane(solid, Eigen::Vector3d::UnitX(), hi);
  add_plane(solid, -Eigen::Vector3d::UnitY(), lo);
  add_plane(solid, Eigen::Vector3d::UnitY(), hi);
  add_plane(solid, -Eigen::Vector3d::UnitZ(), lo);
  // Top: z = h0 + slope * (a - a0) along the ramp axis a.
  const int a = ramp.axis == RampAxis::kX ? 0 : 1;
  const double length = ramp.max_xy_m[a] - ramp.min_xy_m[a];
  const double slope = (ramp.end_height_m - ramp.start_height_m) / length;
  Eigen::Vector3d top_normal = Eigen::Vector3d::UnitZ();
  top_normal[a] = -slope;
  Eigen::Vector3d top_point = lo;
  top_point.z() = ramp.start_height_m;
  add_plane(solid, top_normal, top_point);
  solid.bounds_min_m = lo;
  solid.bounds_max_m = hi;
  solid.bounds_max_m.z() = std::max(ramp.start_height_m, ramp.end_height_m);
  return solid;
}

double ramp_height_at(const Ramp& ramp, const Eigen::Vector2d& xy_m) {
  const int a = ramp.axis == RampAxis::kX ? 0 : 1;
  const double t = (xy_m[a] - ramp.min_xy_m[a]) / (ramp.max_xy_m[a] - ramp.min_xy_m[a]);
  return ramp.start_height_m + t * (ramp.end_height_m - ramp.start_height_m);
}

std::vector<ConvexSolid> scene_solids(const Scene& scene) {
  std::vector<ConvexSolid> solids;
  solids.reserve(scene.boxes.size() + scene.ramps.size() + scene.overhangs.size());
  for (std::size_t i = 0; i < scene.boxes.size(); ++i) {
    check_box(scene, scene.boxes[i], "box", i);
    solids.push_back(solid_from_box(scene.boxes[i], SolidKind::kBox, static_cast<int>(i)));
  }
  for (std::size_t i = 0; i < scene.ramps.size(); ++i) {
    const Ramp& r = scene.ramps[i];
    const bool ok = r.min_xy_m.allFinite() && r.max_xy_m.allFinite() &&
                    (r.max_xy_m.array() > r.min_xy_m.array()).all() && std::isfinite(r.start_height_m) &&
                    std::isfinite(r.end_height_m) && r.start_height_m >= 0.0 && r.end_height_m >= 0.0 &&
                    std::max(r.start_height_m, r.end_height_m) > 0.0;
    if (!ok) {
      throw InputError(where(scene), "ramp " + std::to_string(i) +
                                         ": needs a non-empty footprint and heights >= 0, not both 0");
    }
    solids.push_back(solid_from_ramp(r, static_cast<int>(i)));
  }
  for (std::size_t i = 0; i < scene.overhangs.size(); ++i) {
    check_box(scene, scene.overhangs[i], "overhang", i);
    if (scene.overhangs[i].min_m.z() <= 0.0) {
      throw InputError(where(scene), "overhang " + std::to_string(i) + ": its bottom must be above the floor");
    }
    solids.push_back(solid_from_box(scene.overhangs[i], SolidKind::kOverhang, static_cast<int>(i)));
  }
  return solids;
}

bool scene_contains(const std::vector<ConvexSolid>& solids, const Eigen::Vector3d& p_m) {
  if (p_m.z() < 0.0) return true;
  return std::any_of(solids.begin(), solids.end(), [&](const ConvexSolid& s) { return s.contains(p_m); });
}

}  // namespace travd::sim
