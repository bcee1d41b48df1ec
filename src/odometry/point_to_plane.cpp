#include "odometry/point_to_plane.hpp"

#include <cmath>
#include <numbers>

namespace travd {
namespace {

float robust_weight(RobustLoss loss, float r, float scale) {
  const float a = std::abs(r);
  if (loss == RobustLoss::kHuber) return a <= scale ? 1.0f : scale / a;
  if (a >= scale) return 0.0f;
  const float t = 1.0f - (r / scale) * (r / scale);
  return t * t;
}

}  // namespace

AssociationLimits AssociationLimits::from(const OdometryConfig& config) {
  AssociationLimits limits;
  limits.max_distance_sq_m2 = static_cast<float>(config.max_correspondence_m * config.max_correspondence_m);
  limits.min_normal_cos = static_cast<float>(std::cos(config.max_normal_angle_deg * std::numbers::pi / 180.0));
  limits.loss = config.robust_loss;
  limits.robust_scale_m = static_cast<float>(config.robust_scale_m);
  return limits;
}

void accumulate_point_to_plane(const NormalImage& current, const KeyframeModel& model,
                               const Eigen::Isometry3d& keyframe_from_current, int stride_px,
                               const AssociationLimits& limits, PointToPlaneSums& out) {
  out = PointToPlaneSums{};
  const Eigen::Matrix3f rotation = keyframe_from_current.linear().cast<float>();
  const Eigen::Vector3f translation = keyframe_from_current.translation().cast<float>();
  // Float partial sums per image row (at most a few hundred terms, so ~1e-5
  // relative error), flushed into double sums: SIMD-friendly in the loop,
  // exact enough over the tens of thousands of pairs of a frame.
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  const int width = current.width_px;
  for (int v = stride_px / 2; v < current.height_px; v += stride_px) {
    Eigen::Matrix<float, 6, 6> row_h = Eigen::Matrix<float, 6, 6>::Zero();
    Eigen::Matrix<float, 6, 1> row_g = Eigen::Matrix<float, 6, 1>::Zero();
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(width);
    for (int u = stride_px / 2; u < width; u += stride_px) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      const Eigen::Vector3f& p = current.points_m[i];
      const Eigen::Vector3f& nc = current.normals[i];
      // NaN compares false: one test per vector rejects missing depth or normal.
      if (!(p.z() > 0.0f) || !(nc.z() == nc.z())) continue;
      ++out.valid_samples;
      const Eigen::Vector3f q = rotation * p + translation;
      const int k = model.lookup(q);
      if (k < 0) continue;
      const Eigen::Vector3f& m = model.point(k);
      if (!(m.z() > 0.0f)) continue;
      const Eigen::Vector3f d = q - m;
      if (!(d.squaredNorm() <= limits.max_distance_sq_m2)) continue;
      const Eigen::Vector3f& n = model.normal(k);
      if (!((rotation * nc).dot(n) >= limits.min_normal_cos)) continue;

      const float r = n.dot(d);
      const float w = robust_weight(limits.loss, r, limits.robust_scale_m);
      if (w <= 0.0f) continue;
      const Eigen::Vector3f c = q.cross(n);
      const Eigen::Matrix<float, 6, 1> j(c.x(), c.y(), c.z(), n.x(), n.y(), n.z());
      const Eigen::Matrix<float, 6, 1> wj = w * j;
      row_h.noalias() += wj * j.transpose();
      row_g += wj * r;
      out.weight_sum += w;
      out.residual_sq_sum += r * r;
      out.range_sq_sum += q.squaredNorm();
      ++out.inliers;
    }
    h += row_h.cast<double>();
    g += row_g.cast<double>();
  }
  out.jtwj = h;
  out.jtwr = g;
}

}  // namespace travd
