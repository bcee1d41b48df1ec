#include "odometry/point_to_plane.hpp"

#include "core/angles.hpp"
#include "core/cpu_features.hpp"
#include "odometry/point_to_plane_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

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
  limits.min_normal_cos = static_cast<float>(std::cos(radians_from_degrees(config.max_normal_angle_deg)));
  limits.loss = config.robust_loss;
  limits.robust_scale_m = static_cast<float>(config.robust_scale_m);
  return limits;
}

void SampleSet::reserve(int width_px, int height_px, int stride_px) {
  const auto per_axis = [stride_px](int n) {
    return static_cast<std::size_t>((n + stride_px - 1 - stride_px / 2) / stride_px);
  };
  const std::size_t capacity = (per_axis(width_px) * per_axis(height_px) + 7) / 8 * 8;
  for (std::vector<float>* v : {&px, &py, &pz, &nx, &ny, &nz}) v->assign(capacity, 0.0f);
  count = 0;
}

void gather_samples(const NormalImage& frame, int stride_px, const LocalNormals& normals, SampleSet& out) {
  const bool own_normals = normals.enabled();
  std::size_t count = 0;
  for (int v = stride_px / 2; v < frame.height_px; v += stride_px) {
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(frame.width_px);
    // The next sampled row's lines are fetched while this row is read: the
    // rows lie stride_px image rows apart, a jump the hardware prefetcher does
    // not follow, so without this each row starts on cache misses (the 7.4 MB
    // of points and normals are not in L2). travd odometry: -15 % a frame.
    const std::size_t next_row =
        v + stride_px < frame.height_px
            ? row + static_cast<std::size_t>(stride_px) * static_cast<std::size_t>(frame.width_px)
            : row;
    for (int u = stride_px / 2; u < frame.width_px; u += stride_px) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      __builtin_prefetch(frame.points_m.data() + next_row + static_cast<std::size_t>(u));
      __builtin_prefetch(frame.normals.data() + next_row + static_cast<std::size_t>(u));
      const Eigen::Vector3f& p = frame.points_m[i];
      if (!(p.z() > 0.0f)) continue;
      const Eigen::Vector3f n = own_normals ? normals.at(u, v) : frame.normals[i];
      // NaN compares false: one test per vector rejects a missing normal.
      if (!(n.z() == n.z())) continue;
      if (count == out.px.size()) throw std::invalid_argument("gather_samples: SampleSet reserved for a larger stride");
      out.px[count] = p.x(), out.py[count] = p.y(), out.pz[count] = p.z();
      out.nx[count] = n.x(), out.ny[count] = n.y(), out.nz[count] = n.z();
      ++count;
    }
  }
  out.count = count;
}

void accumulate_point_to_plane(const SampleSet& samples, const KeyframeModel& model,
                               const Eigen::Isometry3d& keyframe_from_current, const AssociationLimits& limits,
                               PointToPlaneSums& out, PointToPlanePath path) {
  out = PointToPlaneSums{};
  const std::size_t count = samples.count;
  out.valid_samples = static_cast<int>(count);
  const Eigen::Matrix3f rotation = keyframe_from_current.linear().cast<float>();
  const Eigen::Vector3f translation = keyframe_from_current.translation().cast<float>();
  if (path == PointToPlanePath::kSimd && cpu_has_avx2_fma()) {
    odometry_detail::KernelInput in{};
    in.px = samples.px.data();
    in.py = samples.py.data();
    in.pz = samples.pz.data();
    in.nx = samples.nx.data();
    in.ny = samples.ny.data();
    in.nz = samples.nz.data();
    in.count = samples.count;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) in.rotation[a][b] = rotation(a, b);
      in.translation[a] = translation(a);
    }
    const KeyframeModel::Projection projection = model.projection();
    in.records = model.records();
    in.fx = projection.fx;
    in.fy = projection.fy;
    in.cx = projection.cx;
    in.cy = projection.cy;
    in.width = projection.width;
    in.height = projection.height;
    in.max_distance_sq_m2 = limits.max_distance_sq_m2;
    in.min_normal_cos = limits.min_normal_cos;
    in.robust_scale_m = limits.robust_scale_m;
    in.huber = limits.loss == RobustLoss::kHuber;
    odometry_detail::KernelSums sums{};
    odometry_detail::accumulate_avx2(in, sums);
    int k = 0;
    for (int a = 0; a < 6; ++a) {
      out.jtwr(a) = sums.g[a];
      for (int b = a; b < 6; ++b, ++k) out.jtwj(a, b) = out.jtwj(b, a) = sums.h[k];
    }
    out.weight_sum = sums.weight_sum;
    out.residual_sq_sum = sums.residual_sq_sum;
    out.range_sq_sum = sums.range_sq_sum;
    out.inliers = static_cast<int>(sums.inliers);
    return;
  }
  // Float partial sums per block (~1e-5 relative error over 256 terms),
  // flushed into double: SIMD-friendly in the loop, exact enough overall.
  constexpr std::size_t kBlock = 256;
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t begin = 0; begin < count; begin += kBlock) {
    Eigen::Matrix<float, 6, 6> block_h = Eigen::Matrix<float, 6, 6>::Zero();
    Eigen::Matrix<float, 6, 1> block_g = Eigen::Matrix<float, 6, 1>::Zero();
    const std::size_t end = std::min(count, begin + kBlock);
    for (std::size_t s = begin; s < end; ++s) {
      const Eigen::Vector3f p(samples.px[s], samples.py[s], samples.pz[s]);
      const Eigen::Vector3f nc(samples.nx[s], samples.ny[s], samples.nz[s]);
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
      block_h.noalias() += wj * j.transpose();
      block_g += wj * r;
      out.weight_sum += w;
      out.residual_sq_sum += r * r;
      out.range_sq_sum += q.squaredNorm();
      ++out.inliers;
    }
    h += block_h.cast<double>();
    g += block_g.cast<double>();
  }
  out.jtwj = h;
  out.jtwr = g;
}

}  // namespace travd
