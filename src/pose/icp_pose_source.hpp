// travd's own depth odometry as a pose source: "icp" (the depth alone) and
// "icp+udp" (the depth refining the robot base's odometry over UDP).
//
// Per frame (the label thread's lookup, with the frame's points and normals):
//  - start: the first frame with a start pose initialises the odometry there:
//    with "icp+udp" the base odometry's camera pose, else the camera at the
//    origin of its gravity-aligned frame lifted by the mount's camera_z_m (the
//    floor at map z = 0, as with the other sources); before that the answer
//    is kUnavailable (icp_no_start).
//  - priors: the frame's gravity (roll and pitch stay consistent with the
//    IMU); with "icp+udp" the base odometry's motion since the previous frame
//    (the initial guess, and the motion in the directions the depth does not
//    observe); else, when consecutive frames carry the Xsens filter's
//    orientation (query.imu_camera_to_world), the rotation between them (the
//    guess's rotation, so a floor-only view's unobserved yaw follows the IMU).
//  - verdict: good -> kGood; degenerate (a floor-only view: in-floor motion
//    and yaw unobserved, taken from the prior or constant velocity) ->
//    kUnreliable, icp_degenerate (fused, map flagged pose_unreliable); lost ->
//    kUnavailable, icp_lost: the frame is not fused, the map is kept and the
//    odometry restarts its model at the predicted pose.
//
// Contract: as PoseSource (pose_source.hpp): one thread calls lookup(),
// noexcept, no lock, no allocation (DepthOdometry::track allocates nothing);
// counters() from any thread. start()/stop() run the UDP receiver of
// "icp+udp". The constructor throws std::invalid_argument for an odometry
// config out of range.
#pragma once

#include <atomic>
#include <memory>
#include <optional>

#include "odometry/depth_odometry.hpp"
#include "pose/pose_source.hpp"

namespace travd::pose {

class IcpPoseSource final : public PoseSource {
 public:
  // prior: the base odometry for "icp+udp", nullptr for "icp".
  IcpPoseSource(const OdometryConfig& config, const Intrinsics& intrinsics, const CameraMount& mount,
                std::unique_ptr<UdpOdometryPoseSource> prior);

  [[nodiscard]] const char* name() const noexcept override { return prior_ ? "icp+udp" : "icp"; }
  void start() override;
  void stop() noexcept override;
  [[nodiscard]] PoseEstimate lookup(const PoseQuery& query) noexcept override;
  [[nodiscard]] PoseSourceCounters counters() const noexcept override;

 private:
  // The pose the odometry starts from, if this frame offers one.
  [[nodiscard]] std::optional<CameraToMap> start_pose(const PoseQuery& query,
                                                      const std::optional<CameraToMap>& prior_pose) const noexcept;
  void count(const OdometryResult& result, bool prior_used) noexcept;

  DepthOdometry odometry_;
  CameraMount mount_;
  std::unique_ptr<UdpOdometryPoseSource> prior_;
  bool started_ = false;
  std::optional<CameraToMap> last_prior_pose_;
  std::optional<Eigen::Quaterniond> last_imu_camera_to_world_;

  std::atomic<std::uint64_t> frames_{0}, good_{0}, degenerate_{0}, lost_{0}, keyframes_{0}, prior_used_{0},
      rotation_prior_used_{0};
  std::atomic<double> inlier_share_{0.0}, rms_residual_m_{0.0};
  std::atomic<std::uint8_t> weak_mask_{0};
};

}  // namespace travd::pose
