#include "odometry/degeneracy.hpp"

#include <Eigen/Eigenvalues>

namespace travd {

ConstrainedStep solve_constrained(const Matrix6d& information, const Vector6d& gradient,
                                  double per_inlier_information, double rotation_scale_m,
                                  const WeakThresholds& thresholds, const Matrix6d& previous_weak_projector) {
  ConstrainedStep out;
  if (!information.allFinite() || !gradient.allFinite() || !(per_inlier_information > 0.0) ||
      !(rotation_scale_m > 0.0)) {
    return out;
  }
  // x = D x' with x' = (L w, t): scaled H' = D H D, b' = D b.
  Vector6d d;
  d << 1.0 / rotation_scale_m, 1.0 / rotation_scale_m, 1.0 / rotation_scale_m, 1.0, 1.0, 1.0;
  const Matrix6d scaled = d.asDiagonal() * information * d.asDiagonal() / per_inlier_information;
  const Vector6d scaled_gradient = d.cwiseProduct(gradient) / per_inlier_information;

  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(scaled);
  if (eigen.info() != Eigen::Success) return out;
  out.eigenvalues = eigen.eigenvalues();
  out.eigenvectors = eigen.eigenvectors();

  Vector6d scaled_step = Vector6d::Zero();
  const double band = thresholds.rejoin_eigenvalue - thresholds.min_eigenvalue;
  for (int k = 0; k < 6; ++k) {
    const auto v = out.eigenvectors.col(k);
    const double lambda = out.eigenvalues(k);
    if (!(lambda >= thresholds.min_eigenvalue && lambda > 0.0)) {
      // Weak: no step; the guess stays.
      ++out.weak_count;
      out.weak_projector += v * v.transpose();
      out.held_projector += v * v.transpose();
      continue;
    }
    double share = 1.0;
    const bool was_weak = v.dot(previous_weak_projector * v) > 0.5;
    if (was_weak && lambda < thresholds.rejoin_eigenvalue && band > 0.0) {
      // Rejoining: still counted weak, and the step is admitted in
      // proportion to how far the information has risen through the band.
      share = (lambda - thresholds.min_eigenvalue) / band;
      ++out.weak_count;
      out.weak_projector += v * v.transpose();
    }
    scaled_step -= share * v * (v.dot(scaled_gradient) / lambda);
  }
  for (int axis = 0; axis < 6; ++axis) {
    if (out.weak_projector(axis, axis) > 0.5) {
      out.weak_mask = static_cast<std::uint8_t>(out.weak_mask | (1u << axis));
    }
  }
  out.step = d.cwiseProduct(scaled_step);
  out.ok = out.step.allFinite();
  if (!out.ok) out.step.setZero();
  return out;
}

}  // namespace travd
