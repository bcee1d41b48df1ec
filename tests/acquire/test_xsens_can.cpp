// Decoding of hand-built Xsens MTi CAN frames: byte order, signs, scaling,
// lengths, ids, and the encoder as the decoder's inverse.
#include <catch2/catch.hpp>

#include <cstring>
#include <random>

#include "acquire/xsens_can.hpp"
#include "core/error.hpp"

using travd::CanFrame;
using travd::XsensCanConfig;
using travd::XsensCanDecoder;

namespace {

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.length_bytes = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

// Big-endian two's complement, written out independently of the decoder.
double be_int16(std::uint8_t high, std::uint8_t low) {
  const int unsigned_value = high * 256 + low;
  return unsigned_value >= 32768 ? unsigned_value - 65536 : unsigned_value;
}

}  // namespace

TEST_CASE("acceleration frame decodes big-endian signed axes at 2^-8 m/s^2", "[imu][decode]") {
  XsensCanDecoder decoder;
  const auto message = decoder.decode(frame(0x034, {0x09, 0xCE, 0xFF, 0x00, 0x80, 0x00}));
  const auto* acceleration = std::get_if<travd::XsensAcceleration>(&message);
  REQUIRE(acceleration != nullptr);
  CHECK(acceleration->specific_force_mps2.x() == Approx(be_int16(0x09, 0xCE) / 256.0));
  CHECK(acceleration->specific_force_mps2.x() == Approx(9.8046875));
  CHECK(acceleration->specific_force_mps2.y() == Approx(-1.0));
  CHECK(acceleration->specific_force_mps2.z() == Approx(-128.0));
  CHECK(decoder.counters().acceleration_frames == 1);
  CHECK(decoder.counters().malformed_frames == 0);
}

TEST_CASE("quaternion frame decodes w, x, y, z in wire order", "[imu][decode]") {
  XsensCanDecoder decoder;
  const auto message = decoder.decode(frame(0x021, {0x7F, 0xFF, 0x00, 0x01, 0xFF, 0xFF, 0xC0, 0x00}));
  const auto* quaternion = std::get_if<travd::XsensQuaternion>(&message);
  REQUIRE(quaternion != nullptr);
  const double lsb = 1.0 / 32767.0;
  CHECK(quaternion->imu_to_world.w() == Approx(1.0));
  CHECK(quaternion->imu_to_world.x() == Approx(lsb));
  CHECK(quaternion->imu_to_world.y() == Approx(-lsb));
  CHECK(quaternion->imu_to_world.z() == Approx(-16384.0 * lsb));
  CHECK(decoder.counters().quaternion_frames == 1);
}

TEST_CASE("sample time and status word decode as big-endian uint32", "[imu][decode]") {
  XsensCanDecoder decoder;
  const auto time_message = decoder.decode(frame(0x005, {0x12, 0x34, 0x56, 0x78}));
  const auto* sample_time = std::get_if<travd::XsensSampleTime>(&time_message);
  REQUIRE(sample_time != nullptr);
  CHECK(sample_time->ticks == 0x12345678u);
  CHECK(sample_time->sample_time_s == Approx(305419896e-6));

  // Highest byte set too, so a signed read would show up as negative.
  const auto big_time = decoder.decode(frame(0x005, {0xFF, 0x00, 0x00, 0x01}));
  CHECK(std::get<travd::XsensSampleTime>(big_time).ticks == 0xFF000001u);

  const auto status_message = decoder.decode(frame(0x011, {0x00, 0x00, 0x01, 0x02}));
  const auto* status = std::get_if<travd::XsensStatusWord>(&status_message);
  REQUIRE(status != nullptr);
  CHECK(status->bits == 0x102u);
  CHECK(status->filter_valid());
  CHECK(status->accelerometer_clipping());
  const auto quiet = std::get<travd::XsensStatusWord>(decoder.decode(frame(0x011, {0x80, 0x00, 0x00, 0x00})));
  CHECK_FALSE(quiet.filter_valid());
  CHECK_FALSE(quiet.accelerometer_clipping());
  CHECK(decoder.counters().sample_time_frames == 2);
  CHECK(decoder.counters().status_word_frames == 2);
}

TEST_CASE("wrong lengths are malformed and counted, never decoded", "[imu][decode]") {
  XsensCanDecoder decoder;
  struct Case {
    std::uint32_t id;
    std::uint8_t length;
  };
  const std::array<Case, 8> cases{{{0x034, 5}, {0x034, 8}, {0x021, 6}, {0x021, 0},
                                   {0x005, 3}, {0x005, 8}, {0x011, 2}, {0x011, 9}}};
  std::uint64_t expected_malformed = 0;
  for (const Case& c : cases) {
    CanFrame f;
    f.id = c.id;
    f.length_bytes = c.length;
    const auto message = decoder.decode(f);
    const auto* malformed = std::get_if<travd::XsensMalformed>(&message);
    REQUIRE(malformed != nullptr);
    CHECK(malformed->id == c.id);
    CHECK(malformed->reason == travd::MalformedReason::kWrongLength);
    CHECK(malformed->length_bytes == c.length);
    CHECK(decoder.counters().malformed_frames == ++expected_malformed);
  }
  CHECK(decoder.counters().acceleration_frames == 0);
  CHECK(decoder.counters().quaternion_frames == 0);
  CHECK(decoder.counters().sample_time_frames == 0);
  CHECK(decoder.counters().status_word_frames == 0);
}

TEST_CASE("remote frames on a known id are malformed", "[imu][decode]") {
  XsensCanDecoder decoder;
  CanFrame f = frame(0x034, {0, 0, 0, 0, 0, 0});
  f.remote_request = true;
  const auto message = decoder.decode(f);
  REQUIRE(std::holds_alternative<travd::XsensMalformed>(message));
  CHECK(std::get<travd::XsensMalformed>(message).reason == travd::MalformedReason::kRemoteFrame);
  CHECK(decoder.counters().malformed_frames == 1);
  CHECK(decoder.counters().acceleration_frames == 0);
}

TEST_CASE("unknown ids and extended ids are counted as unknown", "[imu][decode]") {
  XsensCanDecoder decoder;
  const auto foreign = decoder.decode(frame(0x123, {1, 2, 3, 4, 5, 6}));
  REQUIRE(std::holds_alternative<travd::XsensUnknownId>(foreign));
  CHECK(std::get<travd::XsensUnknownId>(foreign).id == 0x123u);

  // Same low bits as the acceleration id, but a 29-bit frame: another message.
  CanFrame extended = frame(0x034, {1, 2, 3, 4, 5, 6});
  extended.extended_id = true;
  const auto message = decoder.decode(extended);
  REQUIRE(std::holds_alternative<travd::XsensUnknownId>(message));
  CHECK(std::get<travd::XsensUnknownId>(message).extended_id);

  CHECK(decoder.counters().unknown_id_frames == 2);
  CHECK(decoder.counters().acceleration_frames == 0);
  CHECK(decoder.counters().malformed_frames == 0);
}

TEST_CASE("ids and scales follow the configuration", "[imu][decode]") {
  XsensCanConfig config;
  config.acceleration_id = 0x100;
  config.acceleration_mps2_per_lsb = 0.01;
  config.sample_time_s_per_tick = 1e-4;
  XsensCanDecoder decoder(config);

  const auto moved = decoder.decode(frame(0x100, {0x00, 0x64, 0xFF, 0x9C, 0x00, 0x00}));
  REQUIRE(std::holds_alternative<travd::XsensAcceleration>(moved));
  CHECK(std::get<travd::XsensAcceleration>(moved).specific_force_mps2.x() == Approx(100 * 0.01));
  CHECK(std::get<travd::XsensAcceleration>(moved).specific_force_mps2.y() == Approx(-100 * 0.01));
  CHECK(std::holds_alternative<travd::XsensUnknownId>(decoder.decode(frame(0x034, {0, 0, 0, 0, 0, 0}))));

  const auto time = decoder.decode(frame(0x005, {0x00, 0x00, 0x27, 0x10}));
  CHECK(std::get<travd::XsensSampleTime>(time).sample_time_s == Approx(10000 * 1e-4));
}

TEST_CASE("unusable decoder configs are rejected naming the key", "[imu][decode][config]") {
  XsensCanConfig duplicate;
  duplicate.quaternion_id = duplicate.acceleration_id;
  CHECK_THROWS_WITH(XsensCanDecoder(duplicate), Catch::Contains("quaternion_id") && Catch::Contains("acceleration_id"));

  XsensCanConfig too_wide;
  too_wide.status_word_id = 0x800;
  CHECK_THROWS_AS(XsensCanDecoder(too_wide), travd::InputError);
  CHECK_THROWS_WITH(XsensCanDecoder(too_wide), Catch::Contains("status_word_id"));

  XsensCanConfig zero_scale;
  zero_scale.acceleration_mps2_per_lsb = 0.0;
  CHECK_THROWS_WITH(XsensCanDecoder(zero_scale), Catch::Contains("acceleration_mps2_per_lsb"));

  XsensCanConfig nan_scale;
  nan_scale.quaternion_per_lsb = std::nan("");
  CHECK_THROWS_WITH(XsensCanDecoder(nan_scale), Catch::Contains("quaternion_per_lsb"));
}

TEST_CASE("encoders are the decoder's inverse to half an LSB and saturate", "[imu][decode][encode]") {
  const XsensCanConfig config;
  XsensCanDecoder decoder(config);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> force(-120.0, 120.0);
  std::uniform_real_distribution<double> component(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d f(force(random), force(random), force(random));
    const auto a = std::get<travd::XsensAcceleration>(decoder.decode(travd::encode_xsens_acceleration(config, f)));
    CHECK((a.specific_force_mps2 - f).cwiseAbs().maxCoeff() <= 0.5 * config.acceleration_mps2_per_lsb + 1e-12);

    const Eigen::Quaterniond q =
        Eigen::Quaterniond(component(random), component(random), component(random), component(random)).normalized();
    const auto d = std::get<travd::XsensQuaternion>(decoder.decode(travd::encode_xsens_quaternion(config, q)));
    CHECK((d.imu_to_world.coeffs() - q.coeffs()).cwiseAbs().maxCoeff() <= 0.5 * config.quaternion_per_lsb + 1e-12);
  }
  const auto saturated = std::get<travd::XsensAcceleration>(
      decoder.decode(travd::encode_xsens_acceleration(config, Eigen::Vector3d(500.0, -500.0, 0.0))));
  CHECK(saturated.specific_force_mps2.x() == Approx(32767.0 / 256.0));
  CHECK(saturated.specific_force_mps2.y() == Approx(-32768.0 / 256.0));

  const CanFrame time = travd::encode_xsens_sample_time(config, 0xA1B2C3D4u);
  CHECK(time.length_bytes == 4);
  CHECK(time.data[0] == 0xA1);
  CHECK(time.data[3] == 0xD4);
  const CanFrame status = travd::encode_xsens_status_word(config, 0x00000002u);
  CHECK(std::get<travd::XsensStatusWord>(decoder.decode(status)).filter_valid());
}
