// Analytic depth images for the normals tests: planes and a floor-box-wall
// scene rendered by exact ray intersection, optional Kinect-like noise; seeded
// random depth; and the validity-mask comparison the path tests share.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "core/types.hpp"
#include "core/angles.hpp"

namespace travd::test {

// Points p with normal.dot(p) + offset == 0 (camera frame, normal unit).
struct Plane {
  Eigen::Vector3d normal;
  double offset_m;
};

inline Eigen::Vector3d pixel_ray(const Intrinsics& k, double u, double v) {
  return {(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0};
}

// Depth (camera z) where the ray of (u, v) meets the plane; 0 when it misses.
inline double plane_depth(const Plane& plane, const Intrinsics& k, int u, int v) {
  const double den = plane.normal.dot(pixel_ray(k, u, v));
  if (std::fabs(den) < 1e-12) return 0.0;
  const double t = -plane.offset_m / den;
  return t > 0.0 ? t : 0.0;
}

// The plane through `point` with `normal`.
inline Plane plane_through(const Eigen::Vector3d& normal, const Eigen::Vector3d& point) {
  const Eigen::Vector3d n = normal.normalized();
  return {n, -n.dot(point)};
}

inline DepthImage render_plane(const Plane& plane, const Intrinsics& k) {
  DepthImage d;
  d.resize(k.width_px, k.height_px);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      d.depth_m[static_cast<std::size_t>(v * k.width_px + u)] = static_cast<float>(plane_depth(plane, k, u, v));
    }
  }
  return d;
}

// Unit normal of `plane` oriented towards the camera at point p.
inline Eigen::Vector3d towards_camera(const Eigen::Vector3d& normal, const Eigen::Vector3d& p) {
  return normal.dot(p) > 0.0 ? Eigen::Vector3d(-normal) : normal;
}

inline double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

// A robot's view: camera 0.6 m above a floor, pitched down 20 deg, a 0.25 m
// box 1.8 m ahead, a wall 4 m ahead. World: x forward, y left, z up.
struct FloorBoxScene {
  double camera_height_m = 0.6;
  double pitch_down_rad = travd::radians_from_degrees(20.0);
  Eigen::Vector3d box_min{1.6, -0.5, 0.0};
  Eigen::Vector3d box_max{2.1, 0.2, 0.25};
  double wall_x_m = 4.0;

  // Rotation taking camera-frame directions (x right, y down, z forward) to world.
  [[nodiscard]] Eigen::Matrix3d world_from_camera() const {
    Eigen::Matrix3d level;  // camera axes in world for a level camera
    level.col(0) = Eigen::Vector3d(0, -1, 0);
    level.col(1) = Eigen::Vector3d(0, 0, -1);
    level.col(2) = Eigen::Vector3d(1, 0, 0);
    return Eigen::AngleAxisd(pitch_down_rad, Eigen::Vector3d::UnitY()).toRotationMatrix() * level;
  }

  // Ray parameter t (p_cam = t * ray, so t is the depth) of the first hit.
  [[nodiscard]] double hit(const Eigen::Vector3d& ray_cam) const {
    const Eigen::Vector3d o(0.0, 0.0, camera_height_m);
    const Eigen::Vector3d d = world_from_camera() * ray_cam;
    double best = std::numeric_limits<double>::infinity();
    if (d.z() < -1e-12) best = std::min(best, -o.z() / d.z());
    if (d.x() > 1e-12) best = std::min(best, (wall_x_m - o.x()) / d.x());
    // Slab test for the box.
    double t0 = 0.0;
    double t1 = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (std::fabs(d[i]) < 1e-12) {
        if (o[i] < box_min[i] || o[i] > box_max[i]) t1 = -1.0;
        continue;
      }
      double a = (box_min[i] - o[i]) / d[i];
      double b = (box_max[i] - o[i]) / d[i];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    if (t0 <= t1 && t0 > 0.0) best = std::min(best, t0);
    return std::isfinite(best) ? best : 0.0;
  }

  // Noise sigma 1.5 mm * z^2 (Kinect-like), hole_fraction of pixels dropped.
  [[nodiscard]] DepthImage render(const Intrinsics& k, bool noisy, double hole_fraction = 0.0,
                                  std::uint32_t seed = 7) const {
    DepthImage out;
    out.resize(k.width_px, k.height_px);
    std::mt19937 rng(seed);
    const auto uniform = [&rng]() { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };
    for (int v = 0; v < k.height_px; ++v) {
      for (int u = 0; u < k.width_px; ++u) {
        double z = hit(pixel_ray(k, u, v));
        if (noisy) {
          const double gauss = std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * M_PI * uniform());
          z += 0.0015 * z * z * gauss;
          if (uniform() < hole_fraction) z = 0.0;
        }
        out.depth_m[static_cast<std::size_t>(v * k.width_px + u)] = static_cast<float>(z);
      }
    }
    return out;
  }
};

// Piecewise-smooth random depth: tilted patches 0.3-6 m (beyond both depth
// bounds) with noise, 5 % holes and the odd NaN or infinity.
inline DepthImage random_depth(const Intrinsics& k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  DepthImage d;
  d.resize(k.width_px, k.height_px);
  const int patch = 8 + static_cast<int>(seed % 40);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      std::mt19937 cell(seed * 7919u + static_cast<unsigned>((v / patch) * 1000 + u / patch));
      std::uniform_real_distribution<double> c(0.0, 1.0);
      const double z0 = 0.3 + 5.7 * c(cell);
      const double z = z0 * (1.0 + 0.004 * (u % patch) * (c(cell) - 0.5) + 0.004 * (v % patch) * (c(cell) - 0.5));
      double value = z + 0.0015 * z * z * (unit(rng) - 0.5);
      const double r = unit(rng);
      if (r < 0.05) value = 0.0;
      if (r > 0.999) value = r > 0.9995 ? std::nan("") : INFINITY;
      d.depth_m[static_cast<std::size_t>(v * k.width_px + u)] = static_cast<float>(value);
    }
  }
  return d;
}

// Pixels where one image has a normal and the other has none.
inline std::size_t mask_mismatches(const NormalImage& a, const NormalImage& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.normals.size(); ++i) {
    n += std::isfinite(a.normals[i].x()) != std::isfinite(b.normals[i].x()) ? 1 : 0;
  }
  return n;
}

}  // namespace travd::test
