// Degeneracy-aware Gauss-Newton step: solve the normal equations only in the
// directions the data observe, keep the initial guess in the others.
//
// Purpose: with only a floor in view, translation along the floor and the yaw
// about its normal leave every point-to-plane residual unchanged; the normal
// equations are then singular in those directions and a plain solve follows
// noise. Here the information matrix is made comparable across directions
// (rotations scaled by a scene distance L, so w -> L w, and divided by the
// information per inlier), eigen-decomposed, and the step is the
// pseudo-inverse solution restricted to the eigenvectors whose eigenvalue
// reaches min_eigenvalue ("solution remapping"). Since every solve starts from
// the prior (or the constant-velocity guess), the weak directions keep it.
//
// Contract: pure, fixed-size, no allocation. A non-finite input gives
// ok = false and a zero step.
#pragma once

#include "odometry/odometry_types.hpp"

namespace travd {

struct ConstrainedStep {
  Vector6d step = Vector6d::Zero();  // left twist (rx ry rz tx ty tz), weak components removed
  Vector6d eigenvalues = Vector6d::Zero();  // ascending, scaled per-inlier information
  Matrix6d eigenvectors = Matrix6d::Identity();  // columns, scaled coordinates
  int weak_count = 0;
  std::uint8_t weak_mask = 0;  // WeakAxis bits
  bool ok = false;
};

// information, gradient: H and b of the linearised problem in twist
// coordinates (step = -H^-1 b in the strong subspace). per_inlier_information
// > 0 normalises H (sum of weights / sigma^2); rotation_scale_m > 0 is L.
[[nodiscard]] ConstrainedStep solve_constrained(const Matrix6d& information, const Vector6d& gradient,
                                                double per_inlier_information, double rotation_scale_m,
                                                double min_eigenvalue);

}  // namespace travd
