#include "daemon/gravity_choice.hpp"

namespace travd::daemon {

GravityChoice choose_gravity(const GravityEstimate& imu, const std::optional<Eigen::Vector3d>& source_gravity_cam,
                             bool fallback_to_source) noexcept {
  const bool usable = imu.gravity_cam_mps2.allFinite() && imu.gravity_cam_mps2.norm() > 0.0;
  GravityChoice choice;
  if (usable && !imu.stale) {
    choice.gravity_cam = imu.gravity_cam_mps2;
    choice.stale = false;
  } else if (fallback_to_source && source_gravity_cam) {
    choice.gravity_cam = source_gravity_cam;
    choice.from_fallback = true;
  } else if (usable) {
    choice.gravity_cam = imu.gravity_cam_mps2;
  }
  return choice;
}

}  // namespace travd::daemon
