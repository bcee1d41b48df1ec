#include "pose/pose_state.hpp"

#include "odometry/odometry_types.hpp"
#include "travd/travd_pose_state.h"

namespace travd::pose {
namespace {

constexpr std::uint32_t u(auto e) { return static_cast<std::uint32_t>(e); }

static_assert(u(PoseStatus::kGood) + 1 == TRAVD_POSE_STATUS_GOOD &&
              u(PoseStatus::kUnreliable) + 1 == TRAVD_POSE_STATUS_UNRELIABLE &&
              u(PoseStatus::kUnavailable) + 1 == TRAVD_POSE_STATUS_UNAVAILABLE);
static_assert(u(PoseSourceKind::kReplay) + 1 == TRAVD_POSE_SOURCE_REPLAY &&
              u(PoseSourceKind::kUdp) + 1 == TRAVD_POSE_SOURCE_UDP &&
              u(PoseSourceKind::kNone) + 1 == TRAVD_POSE_SOURCE_NONE &&
              u(PoseSourceKind::kIcp) + 1 == TRAVD_POSE_SOURCE_ICP &&
              u(PoseSourceKind::kIcpUdp) + 1 == TRAVD_POSE_SOURCE_ICP_UDP);
static_assert(u(PoseReason::kNone) == TRAVD_POSE_REASON_NONE &&
              u(PoseReason::kNoGroundTruth) == TRAVD_POSE_REASON_NO_GROUND_TRUTH &&
              u(PoseReason::kNoGravity) == TRAVD_POSE_REASON_NO_GRAVITY &&
              u(PoseReason::kOdometryEmpty) == TRAVD_POSE_REASON_ODOMETRY_EMPTY &&
              u(PoseReason::kOdometryTooOld) == TRAVD_POSE_REASON_ODOMETRY_TOO_OLD &&
              u(PoseReason::kOdometryTooNew) == TRAVD_POSE_REASON_ODOMETRY_TOO_NEW &&
              u(PoseReason::kOdometryGap) == TRAVD_POSE_REASON_ODOMETRY_GAP &&
              u(PoseReason::kOdometryContended) == TRAVD_POSE_REASON_ODOMETRY_CONTENDED &&
              u(PoseReason::kIcpDegenerate) == TRAVD_POSE_REASON_ICP_DEGENERATE &&
              u(PoseReason::kIcpLost) == TRAVD_POSE_REASON_ICP_LOST &&
              u(PoseReason::kIcpNoStart) == TRAVD_POSE_REASON_ICP_NO_START &&
              u(PoseReason::kOdometryImplausible) == TRAVD_POSE_REASON_ODOMETRY_IMPLAUSIBLE && kPoseReasonCount == 12,
              "a new PoseReason needs its number in include/travd/travd_pose_state.h");
static_assert(kWeakRx == TRAVD_POSE_WEAK_RX && kWeakRy == TRAVD_POSE_WEAK_RY && kWeakRz == TRAVD_POSE_WEAK_RZ &&
              kWeakTx == TRAVD_POSE_WEAK_TX && kWeakTy == TRAVD_POSE_WEAK_TY && kWeakTz == TRAVD_POSE_WEAK_TZ);

}  // namespace

std::uint32_t pose_state_word(PoseSourceKind source, const PoseEstimate& estimate) noexcept {
  return TRAVD_POSE_STATE_MAKE(u(estimate.status) + 1, u(estimate.reason), estimate.weak_axes, u(source) + 1);
}

}  // namespace travd::pose
