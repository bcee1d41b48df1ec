// The depth odometry as a pose source: start pose, the verdicts and their
// reasons, counters. Frames are rendered by the simulator and go through the
// real normals stage (tests/odometry/odometry_scene.hpp).
#include <catch2/catch.hpp>

#include "odometry/odometry_scene.hpp"
#include "pose/icp_pose_source.hpp"

using travd::CameraToMap;
using travd::pose::IcpPoseSource;
using travd::pose::PoseQuery;
using travd::pose::PoseReason;
using travd::pose::PoseStatus;
using travd::test::camera_pose;

namespace {

constexpr double kHeightM = 0.55;

PoseQuery query_for(const CameraToMap& camera_to_world, const travd::NormalImage& normals, double t_s,
                    bool with_gravity = true) {
  PoseQuery q;
  q.capture_time_s = t_s;
  q.normals = &normals;
  if (with_gravity) q.gravity_cam = camera_to_world.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81);
  return q;
}

travd::pose::CameraMount mount() {
  travd::pose::CameraMount m;
  m.camera_z_m = kHeightM;
  return m;
}

}  // namespace

TEST_CASE("icp pose source: starts level at the mount height, then follows the camera", "[pose][icp]") {
  travd::test::OdometryRig rig(travd::test::boxes_scene(3), 640, 480, true);
  IcpPoseSource source(travd::OdometryConfig{}, rig.intrinsics(), mount(), nullptr);
  CHECK(std::string(source.name()) == "icp");
  const CameraToMap a = camera_pose(0.0, 0.0, kHeightM, 0.0, 20.0);
  // Without gravity (and no prior) there is nowhere to start.
  const auto none = source.lookup(query_for(a, rig.render(a), 0.0, false));
  CHECK(none.status == PoseStatus::kUnavailable);
  CHECK(none.reason == PoseReason::kIcpNoStart);

  const auto first = source.lookup(query_for(a, rig.render(a, 2), 1.0 / 30));
  REQUIRE(first.status == PoseStatus::kGood);
  CHECK(first.camera_to_map.translation().isApprox(Eigen::Vector3d(0.0, 0.0, kHeightM), 1e-9));
  // Level: the camera's down is the map's -z, as gravity says.
  const Eigen::Vector3d down_map = first.camera_to_map.linear() * (a.linear().transpose() * -Eigen::Vector3d::UnitZ());
  CHECK(down_map.z() == Approx(-1.0).margin(1e-9));

  // 2 cm forward and half a degree of yaw: the same relative motion.
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.linear() = Eigen::AngleAxisd(0.5 * travd::test::kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  step.translation() = Eigen::Vector3d(0.02, 0.0, 0.0);
  const CameraToMap b = step * a;
  const auto second = source.lookup(query_for(b, rig.render(b, 3), 2.0 / 30));
  REQUIRE(second.status == PoseStatus::kGood);
  const Eigen::Isometry3d measured = first.camera_to_map.inverse() * second.camera_to_map;
  const Eigen::Isometry3d truth = a.inverse() * b;
  CHECK((measured.translation() - truth.translation()).norm() < 0.002);
  CHECK(travd::test::angle_deg(measured.linear().transpose() * truth.linear()) < 0.1);

  const auto c = source.counters();
  REQUIRE(c.has_icp);
  CHECK(c.icp.frames == 2);
  CHECK(c.icp.good == 2);
  CHECK(c.lookups == 3);
  CHECK(c.by_reason[static_cast<std::size_t>(PoseReason::kIcpNoStart)] == 1);
  CHECK(c.icp.inlier_share > 0.5);
}

TEST_CASE("icp pose source: a floor-only view is unreliable, a lost frame unavailable, then it recovers",
          "[pose][icp]") {
  travd::test::OdometryRig floor(travd::test::floor_scene(), 640, 480, true);
  IcpPoseSource source(travd::OdometryConfig{}, floor.intrinsics(), mount(), nullptr);
  const CameraToMap a = camera_pose(0.0, 0.0, kHeightM, 30.0, 25.0);
  REQUIRE(source.lookup(query_for(a, floor.render(a, 1), 0.0)).status == PoseStatus::kGood);
  const auto degenerate = source.lookup(query_for(a, floor.render(a, 2), 1.0 / 30));
  CHECK(degenerate.status == PoseStatus::kUnreliable);
  CHECK(degenerate.reason == PoseReason::kIcpDegenerate);
  CHECK(source.counters().icp.degenerate == 1);
  CHECK(source.counters().icp.weak_mask != 0);

  // A view of something else entirely (a wall right in front of the lens): lost.
  travd::sim::Scene wall_scene;
  wall_scene.boxes.push_back({Eigen::Vector3d(0.6, -3.0, 0.0), Eigen::Vector3d(0.8, 3.0, 3.0)});
  travd::test::OdometryRig wall(wall_scene, 640, 480, true);
  const CameraToMap level = camera_pose(0.0, 0.0, kHeightM, 0.0, 0.0);
  const auto lost = source.lookup(query_for(level, wall.render(level, 3), 2.0 / 30));
  CHECK(lost.status == PoseStatus::kUnavailable);
  CHECK(lost.reason == PoseReason::kIcpLost);
  CHECK(source.counters().icp.lost == 1);
  // The model restarted at that frame: the next frame of the wall tracks again.
  const auto again = source.lookup(query_for(level, wall.render(level, 4), 3.0 / 30));
  CHECK(again.usable());
  CHECK(again.reason != PoseReason::kIcpLost);
}

TEST_CASE("icp pose source: on a floor-only view the yaw the depth cannot see follows the IMU's orientation",
          "[pose][icp]") {
  // The camera turns 1 deg per frame about the vertical over a bare floor:
  // yaw is unobservable. With the Xsens orientation in the queries (in its own
  // world frame, whose heading differs from the map's by 40 deg) the rotation
  // between frames is the prior; without it the odometry holds its
  // constant-velocity guess (rest).
  travd::test::OdometryRig floor(travd::test::floor_scene(), 640, 480, true);
  const Eigen::Quaterniond imu_world_from_map(Eigen::AngleAxisd(40.0 * travd::test::kDeg, Eigen::Vector3d::UnitZ()));
  for (const bool with_imu : {false, true}) {
    INFO((with_imu ? "with" : "without") << " the IMU orientation");
    IcpPoseSource source(travd::OdometryConfig{}, floor.intrinsics(), mount(), nullptr);
    CameraToMap first_pose = CameraToMap::Identity(), last_pose = CameraToMap::Identity();
    constexpr int kFrames = 10;
    for (int k = 0; k < kFrames; ++k) {
      const CameraToMap truth = camera_pose(0.0, 0.0, kHeightM, 1.0 * k, 25.0);
      PoseQuery q = query_for(truth, floor.render(truth, static_cast<std::uint64_t>(k + 1)), k / 30.0);
      if (with_imu) q.imu_camera_to_world = imu_world_from_map * Eigen::Quaterniond(truth.linear());
      const auto e = source.lookup(q);
      REQUIRE(e.usable());
      if (k == 0) first_pose = e.camera_to_map;
      last_pose = e.camera_to_map;
      if (k > 0) CHECK(e.status == PoseStatus::kUnreliable);  // still degenerate: the flag stays
    }
    const Eigen::Vector3d forward_first = first_pose.linear() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d forward_last = last_pose.linear() * Eigen::Vector3d::UnitZ();
    const double turned_deg = std::atan2(forward_first.x() * forward_last.y() - forward_first.y() * forward_last.x(),
                                         forward_first.head<2>().dot(forward_last.head<2>())) /
                              travd::test::kDeg;
    const auto c = source.counters();
    if (with_imu) {
      CHECK(turned_deg == Approx(kFrames - 1.0).margin(0.2));
      CHECK(c.icp.rotation_prior_used == kFrames - 1);
    } else {
      CHECK(std::abs(turned_deg) < 0.5);
      CHECK(c.icp.rotation_prior_used == 0);
    }
  }
}
