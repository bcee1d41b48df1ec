// A depth frame for benchmarks: a level floor 0.55 m below a camera pitched
// down 20 degrees, with a 15 cm box and a ramp in view, by exact ray casting,
// optionally with Kinect-like noise and holes. Benchmarks need realistic point
// counts and column layouts, not accuracy. The one scene generator of the
// benchmarks (tests/pipeline uses it too); the normals tests keep their own
// analytic scenes (tests/normals/depth_scenes.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "core/geometry.hpp"
#include "core/types.hpp"

namespace travd::bench {

struct SyntheticFrame {
  Intrinsics intrinsics;
  DepthImage depth;
  CameraToMap camera_to_map;
};

// Sensor imperfections for stages whose cost depends on them (the normals
// stage treats missing pixels apart). The default is a clean frame.
struct SensorNoise {
  double sigma_m_at_1m = 0.0;  // Gaussian depth noise, sigma = sigma_m_at_1m * z^2
  double hole_fraction = 0.0;  // share of valid pixels dropped to 0 (invalid)
  std::uint32_t seed = 3;
};

inline SyntheticFrame make_synthetic_frame(int width_px, int height_px, const SensorNoise& noise = {}) {
  const bool noisy = noise.sigma_m_at_1m > 0.0 || noise.hole_fraction > 0.0;
  std::mt19937 rng(noise.seed);
  const auto uniform = [&rng] { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };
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
      double z = t_best * ray_cam.z();  // optical-axis depth
      if (!(z > 0.5 && z < 4.5)) {
        z = 0.0;
      } else if (noisy) {
        // Box-Muller; the clean frame draws nothing, so it does not depend on the seed.
        const double gauss = std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * M_PI * uniform());
        z += noise.sigma_m_at_1m * z * z * gauss;
        if (uniform() < noise.hole_fraction) z = 0.0;
      }
      f.depth.depth_m[static_cast<std::size_t>(v * width_px + u)] = static_cast<float>(z);
    }
  }
  return f;
}

}  // namespace travd::bench
