// Depth odometry on real Kinect v1 frames: the first 300 frames (10 s) of the
// TUM RGB-D benchmark's freiburg1_xyz, scored against its motion capture.
// Skipped, with a message, when the data is not beside the clone.
#include <catch2/catch.hpp>

#include <filesystem>

#include "acquire/tum_sequence.hpp"
#include "eval/trajectory_score.hpp"
#include "eval/tum_trajectory.hpp"
#include "normals/normals.hpp"
#include "odometry/depth_odometry.hpp"

TEST_CASE("odometry: TUM fr1_xyz, first 300 frames, ATE < 5 cm", "[odometry][real]") {
  const std::string dir = TRAVD_TUM_FR1_XYZ_DIR;
  if (!std::filesystem::exists(dir + "/depth.txt")) {
    WARN("skipped: TUM fr1_xyz not found at " << dir << " (configure with -DTRAVD_TUM_FR1_XYZ_DIR=...)");
    SUCCEED("skipped");
    return;
  }
  const travd::TumSequence sequence = travd::TumSequence::open(dir);
  REQUIRE(sequence.frame(0).camera_to_world.has_value());
  travd::NormalEstimator normals(travd::NormalsConfig{}, sequence.intrinsics());
  travd::DepthOdometry odometry(travd::OdometryConfig{}, sequence.intrinsics(), *sequence.frame(0).camera_to_world);
  travd::DepthImage depth;
  travd::TumSequence::LoadScratch raw;
  travd::NormalImage image;
  travd::Trajectory estimate;
  int lost = 0;
  for (std::size_t i = 0; i < 300; ++i) {
    sequence.load_depth(i, depth, raw);
    normals.compute(depth, image);
    travd::OdometryInput input;
    input.timestamp_s = sequence.frame(i).timestamp_s;
    const travd::OdometryResult r = odometry.track(image, input);
    lost += r.status == travd::OdometryStatus::kLost ? 1 : 0;
    estimate.push_back({input.timestamp_s, r.camera_to_map});
  }
  const travd::TrajectoryScore s =
      travd::score_trajectory(travd::read_tum_trajectory(dir + "/groundtruth.txt"), estimate);
  INFO("ATE " << s.ate_rmse_m << " m, RPE " << s.rpe_translation_m_per_s << " m/s "
              << s.rpe_rotation_deg_per_s << " deg/s");
  CHECK(lost == 0);
  CHECK(s.associated >= 295);
  CHECK(s.ate_rmse_m < 0.05);
  CHECK(s.rpe_translation_m_per_s < 0.06);
  CHECK(s.rpe_rotation_deg_per_s < 4.0);
}
