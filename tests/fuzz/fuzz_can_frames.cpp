// Fuzz target: what travd does with frames off the CAN bus (acquire/can_imu:
// to_can_frame, count_can_error_frame; acquire/xsens_can: XsensCanDecoder,
// GravityEstimator), in the order CanImuReader::read_one applies them.
//
// Input: records of 14 bytes: can_id with its SocketCAN flags (u32 LE), len
// (any byte: the kernel promises <= 8, the code must not rely on it), 8 data
// bytes, receive-time step in ms (so out-of-order-free but bursty times).
// Properties: nothing throws (decode/update/estimate are noexcept), every
// frame is counted exactly once, a non-stale estimate is finite.
#include <array>
#include <cmath>
#include <cstring>
#include <linux/can.h>

#include "acquire/can_imu.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  constexpr std::size_t kRecord = 14;
  XsensCanDecoder decoder;
  GravityEstimator estimator;
  CanErrorFrameCounters error_frames;
  double now_s = 100.0;
  std::uint64_t data_frames = 0;
  for (std::size_t at = 0; at + kRecord <= size; at += kRecord) {
    std::uint32_t can_id = 0;
    std::memcpy(&can_id, data + at, 4);
    const std::uint8_t len = data[at + 4];
    std::array<std::uint8_t, 8> payload{};
    std::memcpy(payload.data(), data + at + 5, 8);
    now_s += data[at + 13] * 1e-3;
    if ((can_id & CAN_ERR_FLAG) != 0) {
      count_can_error_frame(can_id, payload, error_frames);
      continue;
    }
    ++data_frames;
    const CanFrame frame = to_can_frame(can_id, len, payload);
    FUZZ_CHECK(frame.id <= (frame.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK));
    estimator.update(decoder.decode(frame), now_s);
    const GravityEstimate estimate = estimator.estimate(now_s);
    if (!estimate.stale) FUZZ_CHECK(estimate.gravity_cam_mps2.allFinite() && std::isfinite(estimate.age_s));
    if (estimate.source == GravitySource::kNone) FUZZ_CHECK(estimate.stale);
  }
  const XsensCanCounters& c = decoder.counters();
  FUZZ_CHECK(c.acceleration_frames + c.quaternion_frames + c.sample_time_frames + c.status_word_frames +
                 c.malformed_frames + c.unknown_id_frames ==
             data_frames);
  FUZZ_CHECK(error_frames.error_frames == size / kRecord - data_frames);
  return 0;
}
