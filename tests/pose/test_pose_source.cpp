// The pose sources: replay ground truth, none, and UDP odometry composed with
// gravity and the mount; reliability flags; no allocation per lookup.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/error.hpp"
#include "core/geometry.hpp"
#include "odometry_test_support.hpp"
#include "pose/pose_source.hpp"
#include "support/counting_allocator.hpp"

using namespace travd::pose;
using travd::CameraToMap;
using travd::pose::test::datagram;
using travd::pose::test::LoopbackSender;
using travd::pose::test::monotonic_now_ns;
using travd::pose::test::wait_for;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr std::int64_t kMs = 1000000;
const Eigen::Vector3d kLevelGravity(0.0, 9.81, 0.0);
// Pitched down 20 degrees.
const Eigen::Vector3d kTiltedGravity = 9.81 * Eigen::Vector3d(0.0, std::cos(20 * kDeg), std::sin(20 * kDeg));

CameraToMap ground_truth(double heading, const Eigen::Vector3d& position) {
  CameraToMap t = CameraToMap::Identity();
  t.linear() = yaw_rotation(heading) * *travd::gravity_aligned_rotation(kLevelGravity);
  t.translation() = position;
  return t;
}

std::uint64_t reason_count(const PoseSourceCounters& c, PoseReason r) { return c.by_reason[static_cast<std::size_t>(r)]; }

}  // namespace

TEST_CASE("replay uses the ground truth and holds it when a frame has none", "[pose_source]") {
  ReplayPoseSource source;
  CHECK(std::string(source.name()) == "replay");
  PoseQuery query;
  query.capture_time_s = 1.0;

  // Nothing at all yet: no pose.
  PoseEstimate e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnavailable);
  CHECK(e.reason == PoseReason::kNoGroundTruth);
  CHECK_FALSE(e.usable());

  // Gravity only: a level frame at the origin, flagged.
  query.gravity_cam = kLevelGravity;
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.camera_to_map.linear().isApprox(*travd::gravity_aligned_rotation(kLevelGravity)));

  const CameraToMap truth = ground_truth(30 * kDeg, {1, 2, 0.4});
  query.ground_truth_camera_to_map = truth;
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kGood);
  CHECK(e.reason == PoseReason::kNone);
  CHECK(e.camera_to_map.matrix() == truth.matrix());

  // Next frame without ground truth but tilted: position and heading held,
  // tilt from this frame's gravity.
  query.ground_truth_camera_to_map.reset();
  query.gravity_cam = kTiltedGravity;
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.reason == PoseReason::kNoGroundTruth);
  CHECK(e.camera_to_map.translation().isApprox(Eigen::Vector3d(1, 2, 0.4)));
  CHECK(camera_heading_rad(e.camera_to_map.linear()) == Approx(30 * kDeg).margin(1e-12));
  CHECK(travd::gravity_disagreement_deg(e.camera_to_map, kTiltedGravity) == Approx(0.0).margin(1e-6));

  // Neither ground truth nor gravity: the last ground truth as is.
  query.gravity_cam.reset();
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.camera_to_map.matrix() == truth.matrix());

  const auto c = source.counters();
  CHECK(c.lookups == 5);
  CHECK(c.good == 1);
  CHECK(c.unreliable == 3);
  CHECK(c.unavailable == 1);
  CHECK(reason_count(c, PoseReason::kNoGroundTruth) == 4);
  CHECK_FALSE(c.has_odometry);
}

TEST_CASE("none puts the camera at the origin of its gravity-aligned frame", "[pose_source]") {
  NoPoseSource source;
  PoseQuery query;
  PoseEstimate e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnavailable);
  CHECK(e.reason == PoseReason::kNoGravity);

  query.gravity_cam = kTiltedGravity;
  e = source.lookup(query);
  REQUIRE(e.status == PoseStatus::kGood);
  CHECK(e.camera_to_map.translation() == Eigen::Vector3d::Zero());
  // Forward along map +x, pitched down 20 degrees.
  const Eigen::Vector3d forward = e.camera_to_map.linear() * Eigen::Vector3d::UnitZ();
  CHECK((forward - Eigen::Vector3d(std::cos(20 * kDeg), 0, -std::sin(20 * kDeg))).norm() < 1e-12);

  // A frame without gravity keeps the previous tilt, flagged.
  query.gravity_cam.reset();
  const PoseEstimate held = source.lookup(query);
  CHECK(held.status == PoseStatus::kUnreliable);
  CHECK(held.reason == PoseReason::kNoGravity);
  CHECK(held.camera_to_map.matrix() == e.camera_to_map.matrix());
  // Unusable gravity counts as none.
  query.gravity_cam = Eigen::Vector3d::Zero();
  CHECK(source.lookup(query).status == PoseStatus::kUnreliable);
}

TEST_CASE("udp odometry composes gravity, the interpolated base pose and the mount", "[pose_source]") {
  UdpOdometryPoseSourceConfig config;
  config.receiver.listen_host = "127.0.0.1";
  config.receiver.port = 0;
  config.mount.camera_x_m = 0.3;
  config.mount.camera_z_m = 0.5;
  config.mount.camera_yaw_deg = -90.0;  // looking to the right of the base
  // The drive below (10 m/s, 900 deg/s) is brisk for the geometry's sake.
  config.receiver.max_odometry_speed_mps = 20.0;
  config.receiver.max_odometry_turn_rate_deg_s = 1000.0;
  UdpOdometryPoseSource source(config);
  CHECK(std::string(source.name()) == "udp");
  source.start();

  PoseQuery query;
  query.gravity_cam = kLevelGravity;
  query.capture_time_s = static_cast<double>(monotonic_now_ns()) * 1e-9;
  PoseEstimate e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnavailable);
  CHECK(e.reason == PoseReason::kOdometryEmpty);

  // Base drives from (0,0) heading 0 to (1,0) heading 90 in 100 ms.
  LoopbackSender sender(source.receiver().bound_port());
  const std::int64_t t0 = monotonic_now_ns() - 200 * kMs;
  REQUIRE(sender.send(datagram(1, t0, {0, 0, 0}, 0.0)));
  REQUIRE(sender.send(datagram(2, t0 + 100 * kMs, {1, 0, 0}, 90 * kDeg)));
  REQUIRE(wait_for([&] { return source.receiver().counters().datagrams == 2; }));
  REQUIRE(source.receiver().counters().accepted == 2);

  query.capture_time_s = static_cast<double>(t0 + 50 * kMs) * 1e-9;
  e = source.lookup(query);
  REQUIRE(e.status == PoseStatus::kGood);
  // Base at (0.5, 0, 0) heading 45 deg; camera 0.3 m ahead and 0.5 m up,
  // looking at heading 45 - 90 = -45 deg.
  const double c45 = std::cos(45 * kDeg);
  const Eigen::Vector3d camera_centre(0.5 + 0.3 * c45, 0.3 * c45, 0.5);
  CHECK((e.camera_to_map.translation() - camera_centre).norm() < 1e-6);
  const Eigen::Vector3d forward = e.camera_to_map.linear() * Eigen::Vector3d::UnitZ();
  CHECK((forward - Eigen::Vector3d(c45, -c45, 0)).norm() < 1e-6);

  // Odometry stopped 150 ms before the frame (> max_extrapolation_s = 0.1).
  query.capture_time_s = static_cast<double>(t0 + 250 * kMs) * 1e-9;
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.reason == PoseReason::kOdometryTooNew);
  CHECK(e.camera_to_map.translation().x() == Approx(1.0).margin(1e-9));  // held at the newest base pose

  // Good odometry but no gravity on this frame: tilt held, flagged.
  query.capture_time_s = static_cast<double>(t0 + 50 * kMs) * 1e-9;
  query.gravity_cam.reset();
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.reason == PoseReason::kNoGravity);

  source.stop();
  const auto c = source.counters();
  CHECK(c.has_odometry);
  CHECK(c.lookups == 4);
  CHECK(c.good == 1);
  CHECK(c.by_fit[static_cast<std::size_t>(PoseFit::kEmpty)] == 1);
  CHECK(c.by_fit[static_cast<std::size_t>(PoseFit::kInterpolated)] == 2);
  CHECK(c.by_fit[static_cast<std::size_t>(PoseFit::kTooNew)] == 1);
  CHECK(reason_count(c, PoseReason::kOdometryTooNew) == 1);
  CHECK(c.receiver.accepted == 2);
  CHECK(c.history.inserted == 2);
}

TEST_CASE("implausible odometry is refused and the frames say so", "[pose_source]") {
  UdpOdometryPoseSourceConfig config;
  config.receiver.port = 0;
  UdpOdometryPoseSource source(config);  // defaults: 10 km, 5 m/s, 360 deg/s
  source.start();
  LoopbackSender sender(source.receiver().bound_port());
  PoseQuery query;
  query.gravity_cam = kLevelGravity;

  // The first datagram ever is absurd (a valid CRC, 1e300 m): no pose at all, and why.
  const std::int64_t t0 = monotonic_now_ns() - 300 * kMs;
  REQUIRE(sender.send(datagram(1, t0, {1e300, 0, 0}, 0.0)));
  REQUIRE(wait_for([&] { return source.receiver().counters().datagrams == 1; }));
  query.capture_time_s = static_cast<double>(t0) * 1e-9;
  PoseEstimate e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnavailable);
  CHECK(e.reason == PoseReason::kOdometryImplausible);

  // A plausible pose, then a 1e6 m one and a 50 m jump in 50 ms: the map
  // keeps the plausible pose, flagged, until plausible odometry returns.
  REQUIRE(sender.send(datagram(2, t0 + 100 * kMs, {1, 2, 0}, 0.0)));
  REQUIRE(wait_for([&] { return source.receiver().counters().datagrams == 2; }));
  query.capture_time_s = static_cast<double>(t0 + 100 * kMs) * 1e-9;
  CHECK(source.lookup(query).status == PoseStatus::kGood);
  REQUIRE(sender.send(datagram(3, t0 + 150 * kMs, {1e6, 2, 0}, 0.0)));
  REQUIRE(sender.send(datagram(4, t0 + 150 * kMs, {51, 2, 0}, 0.0)));
  REQUIRE(wait_for([&] { return source.receiver().counters().datagrams == 4; }));
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnreliable);
  CHECK(e.reason == PoseReason::kOdometryImplausible);
  CHECK(e.camera_to_map.translation().x() == Approx(1.0).margin(1e-9));
  CHECK(e.camera_to_map.translation().y() == Approx(2.0).margin(1e-9));

  REQUIRE(sender.send(datagram(5, t0 + 200 * kMs, {1.2, 2, 0}, 0.0)));  // 2 m/s since the last accepted
  REQUIRE(wait_for([&] { return source.receiver().counters().datagrams == 5; }));
  query.capture_time_s = static_cast<double>(t0 + 150 * kMs) * 1e-9;
  e = source.lookup(query);
  CHECK(e.status == PoseStatus::kGood);
  CHECK(e.camera_to_map.translation().x() == Approx(1.1).margin(1e-9));
  source.stop();

  const PoseSourceCounters c = source.counters();
  CHECK(c.receiver.implausible_position == 2);
  CHECK(c.receiver.implausible_motion == 1);
  CHECK(c.receiver.accepted == 2);
  CHECK(c.receiver.sequence_gaps == 0);  // refused, not lost
  CHECK_FALSE(c.receiver.refusing);
  CHECK(reason_count(c, PoseReason::kOdometryImplausible) == 2);
  CHECK(c.history.inserted == 2);
}

TEST_CASE("a UDP source with no gravity ever has no pose", "[pose_source]") {
  UdpOdometryPoseSourceConfig config;
  config.receiver.port = 0;
  UdpOdometryPoseSource source(config);
  PoseQuery query;
  query.capture_time_s = 1.0;
  const PoseEstimate e = source.lookup(query);
  CHECK(e.status == PoseStatus::kUnavailable);
  CHECK(e.reason == PoseReason::kNoGravity);
}

TEST_CASE("lookups allocate nothing after warm-up", "[pose_source][allocation]") {
  UdpOdometryPoseSourceConfig config;
  config.receiver.port = 0;
  UdpOdometryPoseSource udp(config);
  udp.start();
  LoopbackSender sender(udp.receiver().bound_port());
  const std::int64_t t0 = monotonic_now_ns() - 300 * kMs;
  for (std::uint32_t k = 0; k < 20; ++k) {
    REQUIRE(sender.send(datagram(k, t0 + k * 10 * kMs, {0.01 * k, 0, 0}, 0.0)));
  }
  REQUIRE(wait_for([&] { return udp.receiver().counters().datagrams == 20; }));
  REQUIRE(udp.receiver().counters().accepted == 20);
  ReplayPoseSource replay;
  NoPoseSource none;
  PoseHistoryConfig history_config;
  PoseHistory history(history_config);

  PoseQuery query;
  query.gravity_cam = kTiltedGravity;
  query.ground_truth_camera_to_map = ground_truth(0.3, {1, 1, 1});
  query.capture_time_s = static_cast<double>(t0 + 55 * kMs) * 1e-9;
  (void)udp.lookup(query);
  (void)replay.lookup(query);
  (void)none.lookup(query);

  const long before = travd::test::allocation_count();
  int good = 0;
  for (int i = 0; i < 100; ++i) {
    query.capture_time_s = static_cast<double>(t0 + (i % 19) * 10 * kMs + 5 * kMs) * 1e-9;
    if (i % 3 == 0) query.ground_truth_camera_to_map.reset();
    else query.ground_truth_camera_to_map = ground_truth(0.3, {1, 1, 1});
    good += udp.lookup(query).status == PoseStatus::kGood;
    good += replay.lookup(query).status == PoseStatus::kGood;
    good += none.lookup(query).status == PoseStatus::kGood;
    BasePose sample;
    sample.time_s = i;
    (void)history.insert(sample);
    (void)history.lookup(i - 0.5);
    (void)udp.counters();
  }
  const long allocations = travd::test::allocation_count() - before;
  udp.stop();
  CHECK(allocations == 0);
  CHECK(good == 100 + 66 + 100);
}

TEST_CASE("the [pose] config picks the source", "[pose_source]") {
  CHECK(travd::enum_from_name<PoseSourceKind>("replay") == PoseSourceKind::kReplay);
  CHECK(travd::enum_from_name<PoseSourceKind>("udp") == PoseSourceKind::kUdp);
  CHECK(travd::enum_from_name<PoseSourceKind>("none") == PoseSourceKind::kNone);
  CHECK_FALSE(travd::enum_from_name<PoseSourceKind>("gps"));
  CHECK(travd::name_of(PoseSourceKind::kUdp) == "udp");
  PoseConfig config;
  config.source = PoseSourceKind::kNone;
  CHECK(std::string(make_pose_source(config)->name()) == "none");
  config.source = PoseSourceKind::kReplay;
  CHECK(std::string(make_pose_source(config)->name()) == "replay");
  config.source = PoseSourceKind::kUdp;
  config.udp_port = 0;
  CHECK(std::string(make_pose_source(config)->name()) == "udp");
  config.udp_listen_host = "localhost";
  CHECK_THROWS_AS(make_pose_source(config), travd::InputError);
  CHECK(std::string(to_string(PoseReason::kOdometryGap)) == "odometry_gap");
  CHECK(std::string(to_string(PoseStatus::kUnreliable)) == "unreliable");
}
