// The pose_state word published with each map (include/travd/travd_pose_state.h):
// packing, and the public header's names agree with the daemon's own words.
#include <catch2/catch.hpp>

#include <string>

#include "core/enum_names.hpp"
#include "odometry/odometry_types.hpp"
#include "pose/pose_state.hpp"
#include "travd/travd_pose_state.h"

using travd::pose::PoseEstimate;
using travd::pose::PoseReason;
using travd::pose::PoseSourceKind;
using travd::pose::PoseStatus;

TEST_CASE("pose_state: status, reason, weak axes and source packed as the public header reads them", "[pose]") {
  PoseEstimate e;
  e.status = PoseStatus::kUnreliable;
  e.reason = PoseReason::kIcpDegenerate;
  e.weak_axes = travd::kWeakRy | travd::kWeakTx | travd::kWeakTz;
  const std::uint32_t word = travd::pose::pose_state_word(PoseSourceKind::kIcpUdp, e);
  CHECK(TRAVD_POSE_STATE_STATUS(word) == TRAVD_POSE_STATUS_UNRELIABLE);
  CHECK(TRAVD_POSE_STATE_REASON(word) == TRAVD_POSE_REASON_ICP_DEGENERATE);
  CHECK(TRAVD_POSE_STATE_WEAK_AXES(word) == (TRAVD_POSE_WEAK_RY | TRAVD_POSE_WEAK_TX | TRAVD_POSE_WEAK_TZ));
  CHECK(TRAVD_POSE_STATE_SOURCE(word) == TRAVD_POSE_SOURCE_ICP_UDP);
  CHECK(word == TRAVD_POSE_STATE_MAKE(2u, 8u, 0x2Au, 5u));
  // Any reported word is non-zero, so 0 can mean "not reported".
  CHECK(travd::pose::pose_state_word(PoseSourceKind::kReplay, PoseEstimate{}) != 0);
}

TEST_CASE("pose_state: the public header's names are the status document's words", "[pose]") {
  for (std::uint32_t r = 0; r < travd::pose::kPoseReasonCount; ++r) {
    INFO("reason " << r);
    CHECK(std::string(travd_pose_reason_name(r)) == travd::pose::to_string(static_cast<PoseReason>(r)));
  }
  CHECK(std::string(travd_pose_reason_name(travd::pose::kPoseReasonCount)) == "unknown");
  for (const PoseStatus status : {PoseStatus::kGood, PoseStatus::kUnreliable, PoseStatus::kUnavailable}) {
    CHECK(std::string(travd_pose_status_name(static_cast<std::uint32_t>(status) + 1)) ==
          travd::pose::to_string(status));
  }
  for (const auto& [kind, name] : enum_names(PoseSourceKind{})) {
    CHECK(std::string(travd_pose_source_name(static_cast<std::uint32_t>(kind) + 1)) == std::string(name));
  }
}
