// One Gauss-Newton linearisation of point-to-plane ICP against a keyframe.
//
// The current frame is first gathered into a compact list of the stride-th
// pixels (u, v) that have a point p and a normal n_c (gather_samples), so the
// iterations stream through contiguous records instead of two strided images.
// For each sample: q = T p (T = keyframe_from_current), paired with the keyframe
// point m and normal n at q's projection; the pair is kept when
// |q - m| <= max_correspondence_m and (R n_c) . n >= cos(max_normal_angle).
// Residual r = n . (q - m); under a left twist (w, t) of T, q -> q + w x q + t,
// so the Jacobian row is J = [(q x n)^T, n^T]. The robust weight w(r) follows
// RobustLoss; H = sum w J J^T, b = sum w J r (not yet divided by sigma^2).
//
// Numerics: the per-sample transform, tests and rank-one updates run in float
// (the points are float and millimetre-accurate); partial sums over blocks of
// kBlock samples are flushed into double, since tens of thousands of updates
// summed in float would lose digits.
//
// Contract: pure; no allocation; the result is overwritten.
#pragma once

#include "odometry/keyframe_model.hpp"
#include "odometry/local_normals.hpp"
#include "odometry/odometry_config.hpp"
#include "odometry/odometry_types.hpp"

#include <cstdint>
#include <vector>

namespace travd {

// The current frame's samples at one level's stride, structure of arrays so
// the SIMD kernel loads eight at a time. Capacity is fixed by reserve().
struct SampleSet {
  std::vector<float> px, py, pz, nx, ny, nz;
  std::size_t count = 0;
  // Room for the samples of a width x height image at stride_px (padded to 8).
  void reserve(int width_px, int height_px, int stride_px);
};

// Pixels (stride/2 + i*stride, stride/2 + j*stride) with a finite point and
// normal, row by row; the normal is normals.at() (prepared for frame) when
// normals.enabled(), else the frame's. Never allocates once out is reserved for that stride.
void gather_samples(const NormalImage& frame, int stride_px, const LocalNormals& normals, SampleSet& out);

struct PointToPlaneSums {
  Matrix6d jtwj = Matrix6d::Zero();
  Vector6d jtwr = Vector6d::Zero();
  double weight_sum = 0.0;
  double residual_sq_sum = 0.0;  // unweighted r^2 over the inliers
  double range_sq_sum = 0.0;     // |q|^2 over the inliers (for the rotation scale)
  int inliers = 0;
  int valid_samples = 0;  // samples offered (pixels with a point and a normal)
};

struct AssociationLimits {
  float max_distance_sq_m2 = 0.0025f;
  float min_normal_cos = 0.866f;
  RobustLoss loss = RobustLoss::kHuber;
  float robust_scale_m = 0.01f;

  static AssociationLimits from(const OdometryConfig& config);
};

enum class PointToPlanePath : std::uint8_t {
  kScalar,  // reference
  kSimd,    // AVX2 + FMA, eight samples at a time, when the CPU has them; else kScalar
};

void accumulate_point_to_plane(const SampleSet& samples, const KeyframeModel& model,
                               const Eigen::Isometry3d& keyframe_from_current, const AssociationLimits& limits,
                               PointToPlaneSums& out, PointToPlanePath path = PointToPlanePath::kSimd);

namespace odometry_detail {
// The AVX2 kernel (point_to_plane_avx2.cpp); same pairs, same sums up to rounding.
}  // namespace odometry_detail

}  // namespace travd
