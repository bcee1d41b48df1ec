// The point-to-plane normal equations: the AVX2 kernel against the scalar
// reference on rendered frames, both losses, random offsets.
#include <catch2/catch.hpp>

#include "core/cpu_features.hpp"
#include "odometry/point_to_plane.hpp"
#include "odometry_scene.hpp"

using travd::PointToPlanePath;
using travd::PointToPlaneSums;

TEST_CASE("point to plane: the SIMD kernel gives the scalar reference's sums", "[odometry][simd]") {
  if (!travd::cpu_has_avx2_fma()) {
    WARN("skipped: this CPU has no AVX2 + FMA; kSimd runs the scalar path");
    SUCCEED("skipped");
    return;
  }
  travd::test::OdometryRig rig(travd::test::boxes_scene(31), 640, 480, true);
  const travd::CameraToMap a = travd::test::camera_pose(0.0, 0.0, 0.55, 0.0, 20.0);
  travd::KeyframeModel model(rig.intrinsics(), 2);
  const travd::LocalNormals stage_normals(rig.intrinsics(), 0.0, 0.03);  // disabled: the frame's normals
  model.assign(rig.render(a, 1), stage_normals);
  travd::sim::SimRandom rng(9);
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Isometry3d motion = travd::test::random_motion(rng, 0.02 * rng.uniform01(), 2.0 * rng.uniform01());
    const travd::NormalImage& frame = rig.render(a * motion, static_cast<std::uint64_t>(trial + 2));
    travd::SampleSet samples;
    const int stride = trial % 2 == 0 ? 4 : 8;
    samples.reserve(frame.width_px, frame.height_px, stride);
    travd::gather_samples(frame, stride, stage_normals, samples);
    travd::OdometryConfig config;
    config.robust_loss = trial < 3 ? travd::RobustLoss::kHuber : travd::RobustLoss::kTukey;
    const auto limits = travd::AssociationLimits::from(config);
    // Start half-way, so residuals, weights and rejections all occur.
    Eigen::Isometry3d guess = motion;
    guess.translation() *= 0.5;
    PointToPlaneSums scalar, simd;
    travd::accumulate_point_to_plane(samples, model, guess, limits, scalar, PointToPlanePath::kScalar);
    travd::accumulate_point_to_plane(samples, model, guess, limits, simd, PointToPlanePath::kSimd);
    INFO("trial " << trial << " inliers " << scalar.inliers << " / " << simd.inliers);
    REQUIRE(scalar.inliers > 1000);
    CHECK(simd.valid_samples == scalar.valid_samples);
    // Rounding may move a pair across a threshold; a handful at most.
    CHECK(std::abs(simd.inliers - scalar.inliers) <= scalar.inliers / 500 + 2);
    CHECK(simd.weight_sum == Approx(scalar.weight_sum).epsilon(2e-3));
    CHECK(simd.residual_sq_sum == Approx(scalar.residual_sq_sum).epsilon(5e-3));
    CHECK((simd.jtwj - scalar.jtwj).norm() < 2e-3 * scalar.jtwj.norm());
    CHECK((simd.jtwr - scalar.jtwr).norm() < 5e-3 * scalar.jtwr.norm() + 1e-9);
  }
}
