// A depth frame for benchmarks: a level floor 0.55 m below a camera pitched
// down 20 degrees, with a 15 cm box and a ramp in view, by exact ray casting.
// Benchmarks need realistic point counts and column layouts, not accuracy.
#pragma once

#include <cmath>
#include <limits>

#include "core/geometry.hpp"
#include "core/types.hpp"

namespace travd::bench {

struct SyntheticFrame {
  Intrinsics intrinsics;
  DepthImage depth;
  CameraToMap camera_to_map;
};

inline SyntheticFrame make_synthetic_frame(int width_px, int height_px) {
  SyntheticFrame f;
  f.intrinsics = Intrinsics::kinect_default(width_px, height_px);
  f.depth.resize(width_px, height_px);
  const double pitch = 20.0 * M_PI / 180.0, h = 0.55;
  // Camera optical axes in the map frame (x forward, z up).
  const Eigen::Vector3d z_cam(std::cos(pitch), 0, -std::sin(pitch));
  const Eigen::Vector3d x_cam(0, -1, 0);
  const Eigen::Vector3d y_cam = z_cam.cross(x_cam);
  f.camera_to_map = CameraToMap::Identity();
  f.camera_to_map.linear().col(0) = x_cam;
  f.camera_to_map.linear().col(1) = y_cam;
  f.camera_to_map.linear().col(2) = z_cam;
  f.camera_to_map.translation() = Eigen::Vector3d(0, 0, h);
  const Eigen::Vector3d c = f.camera_to_map.translation();
  for (int v = 0; v < height_px; ++v) {
    for (int u = 0; u < width_px; ++u) {
      const Eigen::Vector3d ray_cam((u - f.intrinsics.cx_px) / f.intrinsics.fx_px,
                                    (v - f.intrinsics.cy_px) / f.intrinsics.fy_px, 1.0);
      const Eigen::Vector3d d = f.camera_to_map.linear() * ray_cam;
      double t_best = std::numeric_limits<double>::infinity();
      if (d.z() < -1e-9) t_best = -c.z() / d.z();  // floor
      // Box [1.5, 2.0] x [-0.6, -0.1] x [0, 0.15] by the slab method.
      double t0 = 0, t1 = t_best;
      const double lo[3] = {1.5, -0.6, 0.0}, hi[3] = {2.0, -0.1, 0.15};
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::fabs(d[a]) < 1e-12) {
          hit = c[a] >= lo[a] && c[a] <= hi[a];
          continue;
        }
        double ta = (lo[a] - c[a]) / d[a], tb = (hi[a] - c[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit) t_best = std::min(t_best, t0);
      const double z = t_best * ray_cam.z();  // optical-axis depth
      f.depth.depth_m[static_cast<std::size_t>(v * width_px + u)] =
          (z > 0.5 && z < 4.5) ? static_cast<float>(z) : 0.0f;
    }
  }
  return f;
}

}  // namespace travd::bench
