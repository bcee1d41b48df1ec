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
// Hysteresis: a direction that was weak in the previous frame (it lies mostly
// in previous_weak_projector's subspace) and whose eigenvalue is between
// min_eigenvalue and rejoin_eigenvalue is "rejoining": still counted weak, and
// its step is scaled by how far through that band the eigenvalue is (0 at the
// bottom, 1 at the top). Without it a direction whose information hovers at
// the threshold flickers between kept and estimated, and its estimates there
// are the least reliable ones: each is held by the weak frames that follow,
// and a standing camera walks off by them. A hard hysteresis (no step until
// rejoin_eigenvalue) cured that but held stale velocity through the band on a
// turning drive (3.9 % length error against 1.4 %); the ramp admits the data
// as it firms up, and Gauss-Newton's repeated steps still converge on it.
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
  // Onto the weak (incl. rejoining) subspace, scaled coordinates: the
  // hysteresis memory for the next frame.
  Matrix6d weak_projector = Matrix6d::Zero();
  // Onto the directions that got no step at all (eigenvalue below min): where
  // the caller keeps its guess.
  Matrix6d held_projector = Matrix6d::Zero();
  bool ok = false;
};

// information, gradient: H and b of the linearised problem in twist
// coordinates (step = -H^-1 b in the strong subspace). per_inlier_information
// > 0 normalises H (sum of weights / sigma^2); rotation_scale_m > 0 is L.
// previous_weak_projector: the previous frame's weak_projector (zero: none).
struct WeakThresholds {
  double min_eigenvalue = 0.0;     // below: weak
  double rejoin_eigenvalue = 0.0;  // below, and weak before: rejoining (>= min_eigenvalue)
};
[[nodiscard]] ConstrainedStep solve_constrained(const Matrix6d& information, const Vector6d& gradient,
                                                double per_inlier_information, double rotation_scale_m,
                                                const WeakThresholds& thresholds,
                                                const Matrix6d& previous_weak_projector);

}  // namespace travd
