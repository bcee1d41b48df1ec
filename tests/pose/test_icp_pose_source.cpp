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
