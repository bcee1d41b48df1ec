#include "acquire/xsens_can.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace travd {
namespace {

constexpr std::uint32_t kMaxStandardId = 0x7FF;
constexpr std::uint8_t kAccelerationLength = 6;
constexpr std::uint8_t kQuaternionLength = 8;
constexpr std::uint8_t kSampleTimeLength = 4;
constexpr std::uint8_t kStatusWordLength = 4;

std::int16_t read_be_int16(const std::array<std::uint8_t, 8>& data, std::size_t offset) {
  const auto raw = static_cast<std::uint16_t>((static_cast<unsigned>(data[offset]) << 8) |
                                              static_cast<unsigned>(data[offset + 1]));
  // Two's complement reinterpretation; well defined since C++20.
  return static_cast<std::int16_t>(raw);
}

std::uint32_t read_be_uint32(const std::array<std::uint8_t, 8>& data, std::size_t offset) {
  return (static_cast<std::uint32_t>(data[offset]) << 24) | (static_cast<std::uint32_t>(data[offset + 1]) << 16) |
         (static_cast<std::uint32_t>(data[offset + 2]) << 8) | static_cast<std::uint32_t>(data[offset + 3]);
}

void write_be_int16(std::array<std::uint8_t, 8>& data, std::size_t offset, double value_lsb) {
  const double clamped = std::clamp(std::round(value_lsb), -32768.0, 32767.0);
  const auto raw = static_cast<std::uint16_t>(static_cast<std::int16_t>(clamped));
  data[offset] = static_cast<std::uint8_t>(raw >> 8);
  data[offset + 1] = static_cast<std::uint8_t>(raw & 0xFFu);
}

void write_be_uint32(std::array<std::uint8_t, 8>& data, std::size_t offset, std::uint32_t value) {
  data[offset] = static_cast<std::uint8_t>(value >> 24);
  data[offset + 1] = static_cast<std::uint8_t>((value >> 16) & 0xFFu);
  data[offset + 2] = static_cast<std::uint8_t>((value >> 8) & 0xFFu);
  data[offset + 3] = static_cast<std::uint8_t>(value & 0xFFu);
}

bool positive_finite(double value) { return std::isfinite(value) && value > 0.0; }

[[noreturn]] void reject(const char* config_name, const char* key, const std::string& why) {
  throw InputError(config_name, std::string("key '") + key + "': " + why);
}

void validate(const XsensCanConfig& config) {
  constexpr const char* kName = "XsensCanConfig";
  const std::array<std::pair<const char*, std::uint32_t>, 4> ids{{{"acceleration_id", config.acceleration_id},
                                                                  {"quaternion_id", config.quaternion_id},
                                                                  {"sample_time_id", config.sample_time_id},
                                                                  {"status_word_id", config.status_word_id}}};
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i].second > kMaxStandardId) {
      reject(kName, ids[i].first, "must be a standard 11-bit CAN id (<= 0x7FF), got " + std::to_string(ids[i].second));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (ids[i].second == ids[j].second) {
        reject(kName, ids[i].first, std::string("same CAN id as '") + ids[j].first + "'");
      }
    }
  }
  if (!positive_finite(config.acceleration_mps2_per_lsb)) {
    reject(kName, "acceleration_mps2_per_lsb", "must be positive and finite");
  }
  if (!positive_finite(config.quaternion_per_lsb)) reject(kName, "quaternion_per_lsb", "must be positive and finite");
  if (!positive_finite(config.sample_time_s_per_tick)) {
    reject(kName, "sample_time_s_per_tick", "must be positive and finite");
  }
}

void validate(const GravityEstimatorConfig& config) {
  constexpr const char* kName = "GravityEstimatorConfig";
  const Eigen::Matrix3d& r = config.imu_to_camera_rotation;
  // Loose tolerance: hand-written config matrices carry only a few digits;
  // the constructor re-orthonormalises.
  if (!r.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-3 || r.determinant() <= 0.0) {
    reject(kName, "imu_to_camera_rotation", "must be a proper rotation matrix (orthonormal, determinant +1)");
  }
  if (!config.world_gravity_mps2.allFinite() || config.world_gravity_mps2.norm() <= 0.0) {
    reject(kName, "world_gravity_mps2", "must be a finite non-zero vector");
  }
  if (!positive_finite(config.acceleration_time_constant_s)) {
    reject(kName, "acceleration_time_constant_s", "must be positive and finite");
  }
  if (!positive_finite(config.stale_after_s)) reject(kName, "stale_after_s", "must be positive and finite");
  if (!positive_finite(config.quaternion_norm_tolerance) || config.quaternion_norm_tolerance >= 1.0) {
    reject(kName, "quaternion_norm_tolerance", "must be in (0, 1)");
  }
}

CanFrame make_frame(std::uint32_t id, std::uint8_t length_bytes) {
  CanFrame frame;
  frame.id = id;
  frame.length_bytes = length_bytes;
  return frame;
}

}  // namespace

XsensCanDecoder::XsensCanDecoder(const XsensCanConfig& config) : config_(config) { validate(config_); }

XsensMessage XsensCanDecoder::decode(const CanFrame& frame) noexcept {
  const bool ours = !frame.extended_id &&
                    (frame.id == config_.acceleration_id || frame.id == config_.quaternion_id ||
                     frame.id == config_.sample_time_id || frame.id == config_.status_word_id);
  if (!ours) {
    ++counters_.unknown_id_frames;
    return XsensUnknownId{frame.id, frame.extended_id};
  }
  if (frame.remote_request) {
    ++counters_.malformed_frames;
    return XsensMalformed{frame.id, MalformedReason::kRemoteFrame, frame.length_bytes};
  }
  const auto wrong_length = [&](std::uint8_t expected) {
    if (frame.length_bytes == expected) return false;
    ++counters_.malformed_frames;
    return true;
  };
  const XsensMalformed malformed{frame.id, MalformedReason::kWrongLength, frame.length_bytes};

  if (frame.id == config_.acceleration_id) {
    if (wrong_length(kAccelerationLength)) return malformed;
    ++counters_.acceleration_frames;
    XsensAcceleration out;
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      out.specific_force_mps2[axis] =
          read_be_int16(frame.data, static_cast<std::size_t>(2 * axis)) * config_.acceleration_mps2_per_lsb;
    }
    return out;
  }
  if (frame.id == config_.quaternion_id) {
    if (wrong_length(kQuaternionLength)) return malformed;
    ++counters_.quaternion_frames;
    const double s = config_.quaternion_per_lsb;
    XsensQuaternion out;
    out.imu_to_world = Eigen::Quaterniond(read_be_int16(frame.data, 0) * s, read_be_int16(frame.data, 2) * s,
                                          read_be_int16(frame.data, 4) * s, read_be_int16(frame.data, 6) * s);
    return out;
  }
  if (frame.id == config_.sample_time_id) {
    if (wrong_length(kSampleTimeLength)) return malformed;
    ++counters_.sample_time_frames;
    const std::uint32_t ticks = read_be_uint32(frame.data, 0);
    return XsensSampleTime{ticks, static_cast<double>(ticks) * config_.sample_time_s_per_tick};
  }
  if (wrong_length(kStatusWordLength)) return malformed;
  ++counters_.status_word_frames;
  return XsensStatusWord{read_be_uint32(frame.data, 0)};
}

CanFrame encode_xsens_acceleration(const XsensCanConfig& config, const Eigen::Vector3d& specific_force_mps2) {
  CanFrame frame = make_frame(config.acceleration_id, kAccelerationLength);
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    write_be_int16(frame.data, static_cast<std::size_t>(2 * axis),
                   specific_force_mps2[axis] / config.acceleration_mps2_per_lsb);
  }
  return frame;
}

CanFrame encode_xsens_quaternion(const XsensCanConfig& config, const Eigen::Quaterniond& imu_to_world) {
  CanFrame frame = make_frame(config.quaternion_id, kQuaternionLength);
  const double s = config.quaternion_per_lsb;
  write_be_int16(frame.data, 0, imu_to_world.w() / s);
  write_be_int16(frame.data, 2, imu_to_world.x() / s);
  write_be_int16(frame.data, 4, imu_to_world.y() / s);
  write_be_int16(frame.data, 6, imu_to_world.z() / s);
  return frame;
}

CanFrame encode_xsens_sample_time(const XsensCanConfig& config, std::uint32_t ticks) {
  CanFrame frame = make_frame(config.sample_time_id, kSampleTimeLength);
  write_be_uint32(frame.data, 0, ticks);
  return frame;
}

CanFrame encode_xsens_status_word(const XsensCanConfig& config, std::uint32_t bits) {
  CanFrame frame = make_frame(config.status_word_id, kStatusWordLength);
  write_be_uint32(frame.data, 0, bits);
  return frame;
}

GravityEstimator::GravityEstimator(const GravityEstimatorConfig& config) : config_(config) {
  validate(config_);
  config_.imu_to_camera_rotation =
      Eigen::Quaterniond(config_.imu_to_camera_rotation).normalized().toRotationMatrix();
}

void GravityEstimator::update(const XsensMessage& message, double receive_time_s) noexcept {
  if (const auto* acceleration = std::get_if<XsensAcceleration>(&message)) {
    update_acceleration(*acceleration, receive_time_s);
  } else if (const auto* quaternion = std::get_if<XsensQuaternion>(&message)) {
    update_quaternion(*quaternion, receive_time_s);
  } else if (const auto* status = std::get_if<XsensStatusWord>(&message)) {
    filter_valid_ = status->filter_valid();
    if (!filter_valid_) ++counters_.filter_invalid_status_words;
  } else if (const auto* sample_time = std::get_if<XsensSampleTime>(&message)) {
    last_sample_time_s_ = sample_time->sample_time_s;
  }
  // Malformed and unknown frames carry nothing; the decoder counted them.
}

void GravityEstimator::update_acceleration(const XsensAcceleration& message, double receive_time_s) {
  ++counters_.accelerations_used;
  const double dt_s = receive_time_s - last_acceleration_time_s_;
  // After a gap the filter state describes a pose the robot may have left:
  // restart from the new sample instead of blending with it.
  if (!have_acceleration_ || !(dt_s <= config_.stale_after_s)) {
    filtered_specific_force_imu_mps2_ = message.specific_force_mps2;
  } else {
    const double alpha = 1.0 - std::exp(-std::max(0.0, dt_s) / config_.acceleration_time_constant_s);
    filtered_specific_force_imu_mps2_ += alpha * (message.specific_force_mps2 - filtered_specific_force_imu_mps2_);
  }
  have_acceleration_ = true;
  last_acceleration_time_s_ = std::max(last_acceleration_time_s_, receive_time_s);
}

void GravityEstimator::update_quaternion(const XsensQuaternion& message, double receive_time_s) {
  const double norm = message.imu_to_world.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > config_.quaternion_norm_tolerance) {
    ++counters_.quaternions_rejected;
    return;
  }
  ++counters_.quaternions_used;
  const Eigen::Matrix3d imu_to_world = message.imu_to_world.normalized().toRotationMatrix();
  gravity_from_orientation_cam_mps2_ =
      config_.imu_to_camera_rotation * (imu_to_world.transpose() * config_.world_gravity_mps2);
  // p_world = R_imu_to_world p_imu and p_cam = R_imu_to_camera p_imu.
  camera_to_world_ = Eigen::Quaterniond(imu_to_world * config_.imu_to_camera_rotation.transpose()).normalized();
  have_quaternion_ = true;
  last_quaternion_time_s_ = std::max(last_quaternion_time_s_, receive_time_s);
}

GravityEstimate GravityEstimator::estimate(double now_s) const noexcept {
  GravityEstimate out;
  const bool orientation_usable = have_quaternion_ && (filter_valid_ || !config_.require_filter_valid);
  const double orientation_age_s = std::max(0.0, now_s - last_quaternion_time_s_);
  const double acceleration_age_s = std::max(0.0, now_s - last_acceleration_time_s_);

  const auto use_orientation = [&] {
    out.gravity_cam_mps2 = gravity_from_orientation_cam_mps2_;
    out.camera_to_world = camera_to_world_;
    out.source = GravitySource::kOrientation;
    out.age_s = orientation_age_s;
  };
  const auto use_acceleration = [&] {
    out.gravity_cam_mps2 = -(config_.imu_to_camera_rotation * filtered_specific_force_imu_mps2_);
    out.source = GravitySource::kAcceleration;
    out.age_s = acceleration_age_s;
  };

  if (orientation_usable && orientation_age_s <= config_.stale_after_s) {
    use_orientation();
    out.stale = false;
  } else if (have_acceleration_ && acceleration_age_s <= config_.stale_after_s) {
    use_acceleration();
    out.stale = false;
  } else {
    // Nothing fresh: hand back the newest usable value, flagged, so the
    // caller can decide between holding it and degrading the map.
    if (orientation_usable && (!have_acceleration_ || orientation_age_s <= acceleration_age_s)) {
      use_orientation();
    } else if (have_acceleration_) {
      use_acceleration();
    }
    out.stale = true;
  }
  return out;
}

double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm();
  const double nb = b.norm();
  if (!std::isfinite(na) || !std::isfinite(nb) || na <= 0.0 || nb <= 0.0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // atan2 of cross and dot stays accurate for tiny angles, unlike acos.
  return degrees_from_radians(std::atan2(a.cross(b).norm(), a.dot(b)));
}

}  // namespace travd
