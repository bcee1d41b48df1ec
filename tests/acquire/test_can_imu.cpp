// The SocketCAN side on the build host: error-frame classification (pure) and
// clean failures. Real traffic over a CAN kernel is tested in tests/vm.
#include <catch2/catch.hpp>

#include <linux/can.h>
#include <linux/can/error.h>

#include <cerrno>
#include <string>
#include <variant>

#include "acquire/can_imu.hpp"
#include "core/error.hpp"

using travd::CanErrorClass;
using travd::CanErrorFrameCounters;

TEST_CASE("error frames are counted by every class bit they carry", "[imu][can]") {
  CanErrorFrameCounters counters;
  std::array<std::uint8_t, 8> data{};
  travd::count_can_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_BUSOFF, data, counters);
  travd::count_can_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, data, counters);
  travd::count_can_error_frame(CAN_ERR_FLAG | CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT, data, counters);
  CHECK(counters.error_frames == 3);
  CHECK(counters.count(CanErrorClass::kController) == 2);
  CHECK(counters.count(CanErrorClass::kBusOff) == 1);
  CHECK(counters.count(CanErrorClass::kNoAck) == 1);
  CHECK(counters.count(CanErrorClass::kTxTimeout) == 1);
  CHECK(counters.count(CanErrorClass::kProtocol) == 0);
  CHECK(counters.count(CanErrorClass::kBusError) == 0);
  CHECK_FALSE(counters.have_error_counts);

  data[6] = 97;
  data[7] = 130;
  travd::count_can_error_frame(CAN_ERR_FLAG | CAN_ERR_CNT, data, counters);
  CHECK(counters.count(CanErrorClass::kErrorCounter) == 1);
  CHECK(counters.have_error_counts);
  CHECK(counters.last_tx_error_count == 97);
  CHECK(counters.last_rx_error_count == 130);
}

TEST_CASE("SocketCAN frames reach the decoder with their flags split off and at most 8 bytes", "[imu][can]") {
  const std::array<std::uint8_t, 8> data{1, 2, 3, 4, 5, 6, 7, 8};
  const travd::CanFrame standard = travd::to_can_frame(0x034, 6, data);
  CHECK(standard.id == 0x034);
  CHECK_FALSE(standard.extended_id);
  CHECK_FALSE(standard.remote_request);
  CHECK(standard.length_bytes == 6);
  CHECK(standard.data == std::array<std::uint8_t, 8>{1, 2, 3, 4, 5, 6, 0, 0});

  const travd::CanFrame extended = travd::to_can_frame(CAN_EFF_FLAG | CAN_RTR_FLAG | 0x1ABCDEF0u, 0, data);
  CHECK(extended.id == 0x1ABCDEF0u);
  CHECK(extended.extended_id);
  CHECK(extended.remote_request);
  CHECK(extended.data == std::array<std::uint8_t, 8>{});

  // A standard id keeps only its 11 bits; a length over 8 (which the kernel
  // does not send on CAN_RAW) copies 8 bytes and is left for the decoder to
  // refuse as the wrong length.
  const travd::CanFrame odd = travd::to_can_frame(0x7FFu | 0x800u, 200, data);
  CHECK(odd.id == 0x7FF);
  CHECK(odd.length_bytes == 200);
  CHECK(odd.data == data);
  travd::XsensCanConfig config;
  config.acceleration_id = 0x7FF;
  travd::XsensCanDecoder decoder(config);
  CHECK(std::holds_alternative<travd::XsensMalformed>(decoder.decode(odd)));
}

TEST_CASE("error classes and controller states have names", "[imu][can]") {
  CHECK(std::string(travd::to_string(CanErrorClass::kBusOff)) == "bus-off");
  CHECK(std::string(travd::to_string(CanErrorClass::kErrorCounter)) == "error-counter");
  CHECK(std::string(travd::to_string(travd::CanControllerState::kUnavailable)) == "unavailable");
  CHECK(std::string(travd::to_string(travd::CanControllerState::kErrorPassive)) == "error-passive");
}

TEST_CASE("opening a CAN interface fails cleanly, naming interface and errno", "[imu][can][socket]") {
  travd::CanImuConfig config;
  config.interface_name = "travdnocan0";  // exists nowhere, so this fails on any host
  try {
    travd::CanImuReader reader(config);
    FAIL("opening a missing CAN interface succeeded");
  } catch (const travd::CanOpenError& e) {
    const std::string what = e.what();
    CHECK(e.interface_name() == "travdnocan0");
    CHECK_THAT(what, Catch::Contains("'travdnocan0'") && Catch::Contains("errno " + std::to_string(e.error_number())));
    // Without AF_CAN in the kernel (this build host) socket() itself fails;
    // with it, the interface lookup does.
    const bool no_af_can = e.error_number() == EAFNOSUPPORT;
    const bool no_device = e.error_number() == ENODEV;
    CHECK((no_af_can || no_device));
    if (no_af_can) CHECK_THAT(what, Catch::Contains("socket(PF_CAN, SOCK_RAW, CAN_RAW)"));
    if (no_device) CHECK_THAT(what, Catch::Contains("if_nametoindex"));
  }
}

TEST_CASE("unusable interface names are config errors before any socket", "[imu][can][socket]") {
  travd::CanImuConfig config;
  config.interface_name = "";
  CHECK_THROWS_AS(travd::CanImuReader(config), travd::InputError);
  config.interface_name = "a_name_longer_than_ifnamsiz";
  CHECK_THROWS_WITH(travd::CanImuReader(config), Catch::Contains("interface_name"));
  config.interface_name = "can0";
  config.max_frames_per_poll = 0;
  CHECK_THROWS_AS(travd::CanImuReader(config), travd::InputError);
}

TEST_CASE("invalid decoder config is reported before touching the kernel", "[imu][can][socket]") {
  travd::CanImuConfig config;
  config.interface_name = "travdnocan0";
  config.xsens.quaternion_id = config.xsens.acceleration_id;
  CHECK_THROWS_AS(travd::CanImuReader(config), travd::InputError);
}

TEST_CASE("controller diagnostics of a missing interface are unavailable", "[imu][can]") {
  const auto diagnostics = travd::query_can_controller("travdnocan0");
  CHECK(diagnostics.state == travd::CanControllerState::kUnavailable);
  CHECK_FALSE(diagnostics.error_counters_available);
}
