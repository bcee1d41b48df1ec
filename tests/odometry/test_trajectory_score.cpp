// The trajectory scorer against analytic cases, and TUM trajectory files.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "eval/trajectory_score.hpp"
#include "eval/tum_trajectory.hpp"
#include "sim/random.hpp"
#include "core/angles.hpp"

using travd::StampedPose;
using travd::Trajectory;

namespace {

// 20 s at 30 Hz along a wavy 3D path with a slowly turning camera.
Trajectory wavy_truth() {
  Trajectory truth;
  for (int i = 0; i < 600; ++i) {
    const double t = i / 30.0;
    StampedPose p;
    p.timestamp_s = 100.0 + t;
    p.pose.translation() = Eigen::Vector3d(0.3 * t, std::sin(0.5 * t), 0.2 * std::cos(0.3 * t));
    p.pose.linear() = (Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
    truth.push_back(p);
  }
  return truth;
}

Eigen::Isometry3d rigid(double yaw_deg, const Eigen::Vector3d& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = Eigen::AngleAxisd(travd::radians_from_degrees(yaw_deg), Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  m.translation() = t;
  return m;
}

}  // namespace

TEST_CASE("trajectory score: a rigidly moved copy scores zero", "[eval]") {
  const Trajectory truth = wavy_truth();
  Trajectory estimate;
  const Eigen::Isometry3d offset = rigid(37.0, Eigen::Vector3d(5.0, -2.0, 1.0));
  for (const StampedPose& p : truth) estimate.push_back({p.timestamp_s + 0.004, offset * p.pose});
  const travd::TrajectoryScore s = travd::score_trajectory(truth, estimate);
  CHECK(s.associated == truth.size());
  CHECK(s.ate_rmse_m < 1e-9);
  CHECK(s.rpe_translation_m_per_s < 1e-9);
  CHECK(s.rpe_rotation_deg_per_s < 1e-6);
  CHECK(s.rpe_pairs == truth.size() - 30);  // every pose but the last second's
  CHECK((s.alignment * offset).matrix().isIdentity(1e-9));
}

TEST_CASE("trajectory score: known perturbations give known errors", "[eval]") {
  // Straight line along x at 0.5 m/s; the estimate runs 4 % fast (after a
  // rigid offset) and turns about its own z at 2 deg/s.
  Trajectory truth, estimate;
  const Eigen::Isometry3d offset = rigid(-20.0, Eigen::Vector3d(1.0, 1.0, 0.0));
  const int n = 301;  // 10 s
  for (int i = 0; i < n; ++i) {
    const double t = i / 30.0;
    StampedPose p{t, Eigen::Isometry3d::Identity()};
    p.pose.translation().x() = 0.5 * t;
    truth.push_back(p);
    StampedPose e{t, Eigen::Isometry3d::Identity()};
    e.pose.translation().x() = 0.52 * t;
    e.pose.linear() = Eigen::AngleAxisd(2.0 * travd::radians_from_degrees(t), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    estimate.push_back({t, offset * e.pose});
  }
  const travd::TrajectoryScore s = travd::score_trajectory(truth, estimate);
  // RPE: over 1 s the estimate moves 0.52 m where the truth moves 0.5 m, in
  // a frame turned by the rotation error: |E.t| = |R_i^T (0.52, 0, 0) - (0.5, 0, 0)|
  // varies with i, so compare with the value computed pair by pair.
  double sum_sq = 0.0;
  for (int i = 0; i + 30 < n; ++i) {
    const double a = 2.0 * (i / 30.0) * M_PI / 180.0;
    const Eigen::Vector3d e = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose() *
                                  Eigen::Vector3d(0.52, 0, 0) -
                              Eigen::Vector3d(0.5, 0, 0);
    sum_sq += e.squaredNorm();
  }
  CHECK(s.rpe_pairs == static_cast<std::size_t>(n - 30));
  CHECK(s.rpe_translation_m_per_s == Approx(std::sqrt(sum_sq / (n - 30))).epsilon(1e-9));
  CHECK(s.rpe_rotation_deg_per_s == Approx(2.0).epsilon(1e-6));
  // ATE: a 4 % scale error on a centred line cannot be rotated away:
  // e_i = 0.02 (t_i - 5), RMSE = 0.02 * RMS(t - 5) over t = 0 .. 10 s.
  double rms = 0.0;
  for (int i = 0; i < n; ++i) rms += std::pow(i / 30.0 - 5.0, 2);
  CHECK(s.ate_rmse_m == Approx(0.02 * std::sqrt(rms / n)).epsilon(1e-6));
  CHECK(s.ate_max_m == Approx(0.1).epsilon(1e-6));
}

TEST_CASE("trajectory score: random noise on positions, ATE about its RMS", "[eval]") {
  const Trajectory truth = wavy_truth();
  travd::sim::SimRandom rng(3);
  Trajectory estimate = truth;
  double applied_sq = 0.0;
  for (StampedPose& p : estimate) {
    const Eigen::Vector3d noise = 0.01 * Eigen::Vector3d(rng.gaussian(), rng.gaussian(), rng.gaussian());
    p.pose.translation() += noise;
    applied_sq += noise.squaredNorm();
  }
  const double applied_rms = std::sqrt(applied_sq / static_cast<double>(estimate.size()));
  const travd::TrajectoryScore s = travd::score_trajectory(truth, estimate);
  CHECK(s.ate_rmse_m == Approx(0.01 * std::sqrt(3.0)).epsilon(0.08));
  CHECK(s.ate_rmse_m <= applied_rms);  // the best alignment is no worse than none
  CHECK(s.ate_rmse_m > 0.98 * applied_rms);  // and 6 dof cannot absorb much of 600 random offsets
}

TEST_CASE("trajectory score: association by nearest timestamp", "[eval]") {
  const Trajectory truth = wavy_truth();
  Trajectory estimate;
  for (std::size_t i = 0; i < truth.size(); i += 2) estimate.push_back({truth[i].timestamp_s + 0.01, truth[i].pose});
  estimate.push_back({truth.back().timestamp_s + 5.0, Eigen::Isometry3d::Identity()});  // beyond the truth
  const travd::TrajectoryScore s = travd::score_trajectory(truth, estimate);
  CHECK(s.associated == truth.size() / 2);
  CHECK(s.unmatched == 1);
  CHECK(s.ate_rmse_m < 1e-9);
  Trajectory unordered = {estimate[1], estimate[0]};
  CHECK_THROWS_AS(travd::score_trajectory(truth, unordered), std::invalid_argument);
  CHECK(std::isnan(travd::score_trajectory(truth, {estimate[0]}).ate_rmse_m));
}

TEST_CASE("TUM trajectory files: write, read back, refuse bad lines", "[eval]") {
  const auto dir = std::filesystem::temp_directory_path() / "travd_test_tum_trajectory";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "traj.txt").string();
  const Trajectory truth = wavy_truth();
  travd::write_tum_trajectory(path, truth, "test\ntimestamp tx ty tz qx qy qz qw");
  const Trajectory back = travd::read_tum_trajectory(path);
  REQUIRE(back.size() == truth.size());
  for (std::size_t i = 0; i < back.size(); i += 50) {
    CHECK(back[i].timestamp_s == Approx(truth[i].timestamp_s).margin(1e-6));
    CHECK((back[i].pose.translation() - truth[i].pose.translation()).norm() < 1e-6);
    CHECK(back[i].pose.linear().isApprox(truth[i].pose.linear(), 1e-8));
  }
  const auto refuse = [&](const std::string& text, const std::string& expected) {
    std::ofstream(path) << "# header\n" << text << "\n";
    try {
      (void)travd::read_tum_trajectory(path);
      FAIL("accepted: " << text);
    } catch (const travd::InputError& e) {
      CHECK(e.line() == 2);
      CHECK_THAT(e.what(), Catch::Contains(expected));
    }
  };
  refuse("1.0 0 0 0 0 0 0", "expected 8 fields");
  refuse("1.0 0 0 x 0 0 0 1", "tz");
  refuse("1.0 0 0 0 0 0 0 2", "quaternion norm");
  std::filesystem::remove_all(dir);
}
