// Test fixtures: densely sampled analytic surfaces in the map frame, with
// their exact normals, for the grid and labelling tests.
#pragma once

#include <cmath>
#include <vector>

#include "core/types.hpp"
#include "core/angles.hpp"

namespace travd::test {

struct Cloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  void add(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
    points.push_back(p);
    normals.push_back(n);
  }
};

// Horizontal rectangle [x0,x1) x [y0,y1) at height z, normal up, sampled every step_m.
inline void add_plane(Cloud& cloud, double x0, double x1, double y0, double y1, double z, double step_m = 0.01) {
  for (double y = y0 + step_m / 2; y < y1; y += step_m) {
    for (double x = x0 + step_m / 2; x < x1; x += step_m) {
      cloud.add(Eigen::Vector3f(float(x), float(y), float(z)), Eigen::Vector3f::UnitZ());
    }
  }
}

// Vertical face at x = x_face spanning y in [y0,y1) and z in [z0,z1), normal along normal_x_sign * x.
inline void add_riser(Cloud& cloud, double x_face, double y0, double y1, double z0, double z1, float normal_x_sign,
                      double step_m = 0.01) {
  for (double y = y0 + step_m / 2; y < y1; y += step_m) {
    for (double z = z0 + step_m / 2; z < z1; z += step_m) {
      cloud.add(Eigen::Vector3f(float(x_face), float(y), float(z)), Eigen::Vector3f(normal_x_sign, 0, 0));
    }
  }
}

// Plane rising along x with the given slope, z = (x - x0) * tan(slope).
inline void add_ramp(Cloud& cloud, double x0, double x1, double y0, double y1, double slope_deg, double step_m = 0.01) {
  const double t = std::tan(travd::radians_from_degrees(slope_deg));
  const Eigen::Vector3f n = Eigen::Vector3f(float(-t), 0.f, 1.f).normalized();
  for (double y = y0 + step_m / 2; y < y1; y += step_m) {
    for (double x = x0 + step_m / 2; x < x1; x += step_m) {
      cloud.add(Eigen::Vector3f(float(x), float(y), float((x - x0) * t)), n);
    }
  }
}

}  // namespace travd::test
