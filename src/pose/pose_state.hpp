// The pose_state word of the published map (include/travd/travd_pose_state.h):
// a PoseEstimate and its source packed the way the public header reads them.
//
// Contract: pure, noexcept; the enum values behind each field are checked
// against the public header's numbers at compile time (pose_state.cpp), so
// the C header stays the one description of the word.
#pragma once

#include <cstdint>

#include "pose/pose_source.hpp"

namespace travd::pose {

[[nodiscard]] std::uint32_t pose_state_word(PoseSourceKind source, const PoseEstimate& estimate) noexcept;

}  // namespace travd::pose
