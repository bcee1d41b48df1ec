// The odometry's motion model (constant velocity per frame over a window)
// and the weak-direction hysteresis of the constrained solve.
#include <catch2/catch.hpp>

#include "odometry/degeneracy.hpp"
#include "odometry/motion_model.hpp"
#include "odometry/twist.hpp"
#include "odometry_scene.hpp"

namespace {
using namespace travd;  // NOLINT(google-build-using-namespace): a test of one namespace

// A camera moving with a constant body twist: pose_k = start * step^k.
CameraToMap pose_after(const Eigen::Isometry3d& step, int k) {
  CameraToMap pose = travd::test::camera_pose(1.0, -2.0, 0.55, 30.0, 20.0);
  for (int i = 0; i < k; ++i) pose = pose * step;
  return pose;
}

Eigen::Isometry3d sample_step() {
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.linear() = Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.2, -0.9, 0.1).normalized()).toRotationMatrix();
  step.translation() = Eigen::Vector3d(0.004, -0.001, 0.01);
  return step;
}

double difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return odometry_detail::left_twist_between(a, b).norm();
}
}  // namespace

TEST_CASE("motion model: rest until two poses, then the last frame's motion", "[odometry][motion]") {
  MotionModel model(1);
  CHECK(difference(model.predict(), Eigen::Isometry3d::Identity()) == 0.0);
  const Eigen::Isometry3d step = sample_step();
  model.push(pose_after(step, 0));
  CHECK(difference(model.predict(), Eigen::Isometry3d::Identity()) == 0.0);
  model.push(pose_after(step, 1));
  CHECK(difference(model.predict(), step) < 1e-12);
  model.clear();
  CHECK(difference(model.predict(), Eigen::Isometry3d::Identity()) == 0.0);
}

TEST_CASE("motion model: a window of a constant twist predicts exactly one frame's motion", "[odometry][motion]") {
  const Eigen::Isometry3d step = sample_step();
  for (const int window : {1, 5, 20}) {
    INFO("window " << window << " frames");
    MotionModel model(window);
    for (int k = 0; k < 3; ++k) model.push(pose_after(step, k));
    CHECK(difference(model.predict(), step) < 1e-9);  // fewer poses than the window: what there is
    for (int k = 3; k < 30; ++k) model.push(pose_after(step, k));
    CHECK(difference(model.predict(), step) < 1e-9);
  }
}

TEST_CASE("motion model: a window averages a standing camera's noise", "[odometry][motion]") {
  // Tracked poses of a standing camera, each off by 0.5 mm of noise: the last
  // frame's velocity carries that noise, a 9-frame window about a ninth of it.
  const CameraToMap standing = pose_after(Eigen::Isometry3d::Identity(), 0);
  double last_frame_sq = 0.0, window_sq = 0.0;
  constexpr int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    MotionModel last_frame(1), window(9);
    travd::sim::SimRandom rng(1000 + static_cast<std::uint64_t>(trial));
    for (int k = 0; k < 30; ++k) {
      CameraToMap noisy = standing;
      noisy.translation() += 0.0005 * Eigen::Vector3d(rng.gaussian(), rng.gaussian(), rng.gaussian());
      last_frame.push(noisy);
      window.push(noisy);
    }
    last_frame_sq += last_frame.predict().translation().squaredNorm();
    window_sq += window.predict().translation().squaredNorm();
  }
  const double last_frame_rms = std::sqrt(last_frame_sq / kTrials);
  const double window_rms = std::sqrt(window_sq / kTrials);
  INFO("rms guess: last frame " << last_frame_rms * 1000 << " mm, 9-frame window " << window_rms * 1000 << " mm");
  // Noise of a difference of two poses: 0.5 mm * sqrt(2) * sqrt(3) axes ~ 1.2 mm.
  CHECK(last_frame_rms > 0.0009);
  CHECK(last_frame_rms < 0.0016);
  CHECK(window_rms < last_frame_rms / 6.0);
}

TEST_CASE("constrained solve: a direction weak before is ramped back in through the rejoin band",
          "[odometry][degeneracy]") {
  // Diagonal information in scaled coordinates (rotation_scale 1, one inlier
  // of unit information): direction tx at 1.5x the weak threshold, halfway
  // through the band [1e-3, 2e-3].
  Matrix6d information = Matrix6d::Identity();
  information(3, 3) = 1.5e-3;
  const Vector6d gradient = Vector6d::Constant(-1e-4);
  const WeakThresholds thresholds{1e-3, 2e-3};
  Matrix6d tx_was_weak = Matrix6d::Zero();
  tx_was_weak(3, 3) = 1.0;
  Matrix6d ty_was_weak = Matrix6d::Zero();
  ty_was_weak(4, 4) = 1.0;
  const double full_tx_step = 1e-4 / 1.5e-3;

  const ConstrainedStep fresh = solve_constrained(information, gradient, 1.0, 1.0, thresholds, Matrix6d::Zero());
  REQUIRE(fresh.ok);
  CHECK(fresh.weak_count == 0);
  CHECK(fresh.step(3) == Approx(full_tx_step));

  const ConstrainedStep rejoining = solve_constrained(information, gradient, 1.0, 1.0, thresholds, tx_was_weak);
  REQUIRE(rejoining.ok);
  CHECK(rejoining.weak_count == 1);  // still flagged
  CHECK(rejoining.weak_mask == kWeakTx);
  CHECK(rejoining.step(3) == Approx(0.5 * full_tx_step));  // half the step: halfway through the band
  CHECK(rejoining.step(0) == Approx(1e-4));                // the observed directions step fully
  CHECK(rejoining.weak_projector(3, 3) == Approx(1.0));     // remembered for the next frame
  CHECK(rejoining.held_projector.isZero());                 // but not held at the guess

  // At the bottom of the band the step is nil; another direction weak before
  // does not ramp this one.
  information(3, 3) = 1.0e-3;
  CHECK(solve_constrained(information, gradient, 1.0, 1.0, thresholds, tx_was_weak).step(3) == Approx(0.0));
  CHECK(solve_constrained(information, gradient, 1.0, 1.0, thresholds, ty_was_weak).weak_count == 0);

  // Above the band the direction is observed again.
  information(3, 3) = 2.5e-3;
  const ConstrainedStep rejoined = solve_constrained(information, gradient, 1.0, 1.0, thresholds, tx_was_weak);
  CHECK(rejoined.weak_count == 0);
  CHECK(rejoined.step(3) == Approx(1e-4 / 2.5e-3));
  // Below the weak threshold it is weak and held either way.
  information(3, 3) = 0.5e-3;
  const ConstrainedStep weak = solve_constrained(information, gradient, 1.0, 1.0, thresholds, Matrix6d::Zero());
  CHECK(weak.weak_count == 1);
  CHECK(weak.step(3) == 0.0);
  CHECK(weak.held_projector(3, 3) == Approx(1.0));
}
