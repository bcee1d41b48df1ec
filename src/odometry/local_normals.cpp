#include "odometry/local_normals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/angles.hpp"

namespace travd {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// As the normals stage: a window whose scatter is nearly one-dimensional
// (l2 / l3 below ~1e-3) gives no normal.
constexpr double kMinSpreadRatio = 1e-3;

// The column of adj(C) (C symmetric) with the largest norm: each column is
// l2 l3 (e1 . e_i) e1 + O(l1), so it points along the smallest eigenvector e1.
Eigen::Vector3d largest_column(const Eigen::Matrix3d& a) {
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (a.col(i).squaredNorm() > a.col(best).squaredNorm()) best = i;
  }
  return a.col(best);
}

}  // namespace

LocalNormals::LocalNormals(const Intrinsics& intrinsics, double window_m, double jump_m_at_1m,
                           int max_half_window_px, double keep_stage_within_deg)
    : width_(intrinsics.width_px),
      height_(intrinsics.height_px),
      grid_w_((intrinsics.width_px + 1) / 2),
      grid_h_((intrinsics.height_px + 1) / 2),
      half_window_numerator_(0.5 * window_m * intrinsics.fx_px),
      max_half_window_px_(max_half_window_px),
      jump_per_m2_(static_cast<float>(jump_m_at_1m)),
      keep_stage_cos_(keep_stage_within_deg > 0.0
                          ? static_cast<float>(std::cos(radians_from_degrees(keep_stage_within_deg)))
                          : 2.0f),
      gaps_only_(keep_stage_within_deg >= 90.0) {
  if (!enabled()) return;
  const auto cells = static_cast<std::size_t>(grid_w_) * static_cast<std::size_t>(grid_h_);
  grid_points_.assign(cells, Eigen::Vector3f::Constant(kNaN));
  edge_.assign(cells, 0);
  // Row 0 and column 0 stay zero.
  integral_.assign(static_cast<std::size_t>(grid_w_ + 1) * static_cast<std::size_t>(grid_h_ + 1) * kChannels, 0.0);
}

int LocalNormals::half_window_px(float z) const {
  const double q = std::clamp(half_window_numerator_ / z, 1.0, max_half_window_px_);
  return static_cast<int>(q + 0.5);
}

void LocalNormals::prepare(const NormalImage& frame) {
  if (!enabled()) return;
  if (frame.width_px != width_ || frame.height_px != height_) {
    throw std::invalid_argument("LocalNormals::prepare: frame size differs from the intrinsics");
  }
  frame_ = &frame;
  for (int gv = 0; gv < grid_h_; ++gv) {
    const Eigen::Vector3f* row = frame.points_m.data() + static_cast<std::ptrdiff_t>(2 * gv) * width_;
    Eigen::Vector3f* out = grid_points_.data() + static_cast<std::ptrdiff_t>(gv) * grid_w_;
    for (int gu = 0; gu < grid_w_; ++gu) {
      out[gu] = row[2 * gu].z() > 0.0f ? row[2 * gu] : Eigen::Vector3f(kNaN, kNaN, kNaN);
    }
  }
  // |a - b| > jump * min(a, b)^2; false when either has no depth (NaN).
  const auto jumps = [this](float a, float b) {
    const float m = a < b ? a : b;
    return std::fabs(a - b) > jump_per_m2_ * (m * m);
  };
  std::fill(edge_.begin(), edge_.end(), 0);
  for (int gv = 0; gv < grid_h_; ++gv) {
    for (int gu = 0; gu < grid_w_; ++gu) {
      const std::size_t i = cell(gu, gv);
      const float z = grid_points_[i].z();
      if (gu + 1 < grid_w_ && jumps(z, grid_points_[i + 1].z())) edge_[i] = edge_[i + 1] = 1;
      if (gv + 1 < grid_h_ && jumps(z, grid_points_[i + static_cast<std::size_t>(grid_w_)].z())) {
        edge_[i] = edge_[i + static_cast<std::size_t>(grid_w_)] = 1;
      }
    }
  }
  const std::size_t stride = static_cast<std::size_t>(grid_w_ + 1) * kChannels;
  for (int gv = 0; gv < grid_h_; ++gv) {
    const double* above = integral_.data() + static_cast<std::size_t>(gv) * stride;
    double* out = integral_.data() + static_cast<std::size_t>(gv + 1) * stride;
    double acc[kChannels] = {};
    for (int gu = 0; gu < grid_w_; ++gu) {
      const std::size_t i = cell(gu, gv);
      const Eigen::Vector3f& p = grid_points_[i];
      if (p.z() > 0.0f) {
        const double x = p.x(), y = p.y(), z = p.z();
        const double e[kChannels] = {x, y, z, 1.0, x * x, x * y, x * z, y * y, y * z, z * z, 0.0, 0.0};
        for (int c = 0; c < kChannels; ++c) acc[c] += e[c];
      }
      acc[10] += edge_[i];
      const std::size_t at = static_cast<std::size_t>(gu + 1) * kChannels;
      for (std::size_t c = 0; c < static_cast<std::size_t>(kChannels); ++c) out[at + c] = above[at + c] + acc[c];
    }
  }
}

Eigen::Vector3f LocalNormals::at(int u, int v) const {
  const Eigen::Vector3f* stage =
      keep_stage_cos_ <= 1.0f ? &frame_->normals[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                                                 static_cast<std::size_t>(u)]
                              : nullptr;
  if (gaps_only_ && stage->allFinite()) return *stage;
  const int gu = u / 2, gv = v / 2;
  const Eigen::Vector3f& c = grid_points_[cell(gu, gv)];
  if (!(c.z() > 0.0f)) return Eigen::Vector3f::Constant(kNaN);
  const int half = std::max(1, half_window_px(c.z()) / 2);  // in grid cells
  const int c0 = std::max(gu - half, 0), c1 = std::min(gu + half + 1, grid_w_);
  const int r0 = std::max(gv - half, 0), r1 = std::min(gv + half + 1, grid_h_);
  const double* a = entry(c0, r0);
  const double* b = entry(c1, r0);
  const double* d = entry(c0, r1);
  const double* e = entry(c1, r1);
  double s[kChannels];
  for (int i = 0; i < kChannels; ++i) s[i] = (e[i] - d[i]) - (b[i] - a[i]);
  const double n = s[3];
  if (s[10] != 0.0 || !(n >= kMinValidFraction * static_cast<double>((c1 - c0) * (r1 - r0)))) {
    return Eigen::Vector3f::Constant(kNaN);
  }
  // n^2 times the covariance (never divided: only its eigenvectors matter).
  Eigen::Matrix3d cov;
  cov(0, 0) = n * s[4] - s[0] * s[0];
  cov(0, 1) = cov(1, 0) = n * s[5] - s[0] * s[1];
  cov(0, 2) = cov(2, 0) = n * s[6] - s[0] * s[2];
  cov(1, 1) = n * s[7] - s[1] * s[1];
  cov(1, 2) = cov(2, 1) = n * s[8] - s[1] * s[2];
  cov(2, 2) = n * s[9] - s[2] * s[2];
  const double tr = cov.trace();
  if (!(tr > 0.0)) return Eigen::Vector3f::Constant(kNaN);
  // adj(C) has the eigenvalues l2 l3, l1 l3, l1 l2 (C's eigenvectors): C's
  // smallest eigenvector is its dominant one. trace(adj) = l1 l2 + l1 l3 +
  // l2 l3 against trace(C)^2: the normals stage's spread test.
  Eigen::Matrix3d adj;
  adj(0, 0) = cov(1, 1) * cov(2, 2) - cov(1, 2) * cov(1, 2);
  adj(1, 1) = cov(0, 0) * cov(2, 2) - cov(0, 2) * cov(0, 2);
  adj(2, 2) = cov(0, 0) * cov(1, 1) - cov(0, 1) * cov(0, 1);
  adj(0, 1) = adj(1, 0) = cov(0, 2) * cov(1, 2) - cov(0, 1) * cov(2, 2);
  adj(0, 2) = adj(2, 0) = cov(0, 1) * cov(1, 2) - cov(0, 2) * cov(1, 1);
  adj(1, 2) = adj(2, 1) = cov(0, 1) * cov(0, 2) - cov(0, 0) * cov(1, 2);
  if (!(adj.trace() >= kMinSpreadRatio * tr * tr)) return Eigen::Vector3f::Constant(kNaN);
  // Two steps scale the column by at most (l2 l3)^2 <= tr^4 (n^2 times
  // squared metres: far from overflow) and at least ~(trace(adj) / 3)^2, so
  // one normalisation at the end suffices.
  const Eigen::Vector3d normal = (adj * (adj * largest_column(adj))).normalized();
  const Eigen::Vector3f own = (normal.dot(c.cast<double>()) > 0.0 ? -normal : normal).cast<float>();
  // Both face the camera; NaN compares false.
  return stage != nullptr && stage->dot(own) >= keep_stage_cos_ ? *stage : own;
}

}  // namespace travd
