// UdpOdometryReceiver on loopback: accepted poses reach the history on the
// monotonic time line, every bad datagram is counted by kind, stop() is fast,
// and lookups run concurrently with the receiver thread's inserts.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "core/error.hpp"
#include "odometry_test_support.hpp"
#include "pose/camera_pose.hpp"
#include "pose/udp_odometry.hpp"

using namespace travd::pose;
using travd::pose::test::datagram;
using travd::pose::test::LoopbackSender;
using travd::pose::test::monotonic_now_ns;
using travd::pose::test::wait_for;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr std::int64_t kMs = 1000000;

UdpOdometryConfig loopback_any_port() {
  UdpOdometryConfig c;
  c.listen_host = "127.0.0.1";
  c.port = 0;
  // The drives below jump for the arithmetic's sake; the plausibility gate
  // has its own test case.
  c.max_odometry_speed_mps = 1000.0;
  c.max_odometry_turn_rate_deg_s = 10000.0;
  return c;
}

PoseHistoryConfig history_config() {
  PoseHistoryConfig c;
  c.capacity = 64;
  c.max_interpolation_gap_s = 0.2;
  c.max_extrapolation_s = 0.1;
  return c;
}

}  // namespace

TEST_CASE("start-up failures name host:port", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryConfig c;
  c.listen_host = "robot.local";
  c.port = 47399;
  try {
    UdpOdometryReceiver receiver(c, history);
    FAIL("a hostname was accepted");
  } catch (const travd::InputError& e) {
    CHECK(std::string(e.what()).rfind("robot.local:47399: ", 0) == 0);
  }
  // A port already taken.
  UdpOdometryReceiver first(loopback_any_port(), history);
  UdpOdometryConfig taken = loopback_any_port();
  taken.port = first.bound_port();
  try {
    UdpOdometryReceiver second(taken, history);
    FAIL("a port in use was bound twice");
  } catch (const travd::InputError& e) {
    const std::string what = e.what();
    CHECK(what.rfind("127.0.0.1:" + std::to_string(first.bound_port()) + ": ", 0) == 0);
    CHECK(what.find("bind") != std::string::npos);
  }
  UdpOdometryConfig ipv6 = loopback_any_port();
  ipv6.listen_host = "::1";
  ipv6.max_receipt_skew_s = 0.0;
  CHECK_THROWS_WITH(UdpOdometryReceiver(ipv6, history), Catch::StartsWith("[::1]:0: "));
}

TEST_CASE("poses sent over loopback are interpolated to frame times", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryReceiver receiver(loopback_any_port(), history);
  REQUIRE(receiver.bound_port() != 0);
  receiver.start();
  LoopbackSender sender(receiver.bound_port());

  const std::int64_t t0 = monotonic_now_ns() - 100 * kMs;
  REQUIRE(sender.send(datagram(1, t0, {0, 0, 0}, 0.0)));
  REQUIRE(sender.send(datagram(2, t0 + 50 * kMs, {1, 2, 0}, 40 * kDeg)));
  REQUIRE(sender.send(datagram(3, t0 + 100 * kMs, {2, 4, 0}, 80 * kDeg)));
  REQUIRE(wait_for([&] { return receiver.counters().datagrams == 3; }));
  REQUIRE(receiver.counters().accepted == 3);

  const double t_s = static_cast<double>(t0 + 75 * kMs) * 1e-9;
  const auto result = history.lookup(t_s);
  REQUIRE(result.fit == PoseFit::kInterpolated);
  CHECK(result.pose.position_m.x() == Approx(1.5).margin(1e-6));
  CHECK(result.pose.position_m.y() == Approx(3.0).margin(1e-6));
  CHECK(heading_rad(result.pose.orientation) == Approx(60 * kDeg).margin(1e-6));
  const auto c = receiver.counters();
  CHECK(c.datagrams == 3);
  CHECK(c.rejected() == 0);
  CHECK(c.sequence_gaps == 0);
  CHECK(c.newest_measurement_ns == static_cast<std::uint64_t>(t0 + 100 * kMs));

  // Bad datagrams are counted, not inserted.
  auto corrupt = datagram(4, t0 + 110 * kMs, {9, 9, 9}, 0.0);
  corrupt[25] ^= 0x10;
  REQUIRE(sender.send(corrupt));
  auto wrong_magic = datagram(4, t0 + 110 * kMs, {9, 9, 9}, 0.0);
  wrong_magic[0] = 'X';
  REQUIRE(sender.send(wrong_magic));
  REQUIRE(sender.send(std::span<const std::uint8_t>(corrupt.data(), 20)));
  std::vector<std::uint8_t> oversized(4000, 0);
  REQUIRE(sender.send(oversized));
  REQUIRE(sender.send(datagram(5, t0 + 90 * kMs, {9, 9, 9}, 0.0)));   // older than the newest
  REQUIRE(sender.send(datagram(6, t0 + 100 * kMs, {9, 9, 9}, 0.0)));  // same time as the newest
  REQUIRE(sender.send(datagram(7, t0 - 5000 * kMs, {9, 9, 9}, 0.0)));  // 5 s off: another host's clock
  REQUIRE(sender.send(datagram(10, t0 + 120 * kMs, {3, 6, 0}, 80 * kDeg)));  // 8 and 9 lost... by number
  REQUIRE(wait_for([&] { return receiver.counters().datagrams == 11; }));
  const auto after = receiver.counters();
  CHECK(after.crc_failures == 1);
  CHECK(after.bad_magic == 1);
  CHECK(after.bad_length == 2);
  CHECK(after.out_of_order == 1);
  CHECK(after.duplicates == 1);
  CHECK(after.bad_timestamp == 1);
  CHECK(after.accepted == 4);
  CHECK(after.rejected() == 7);
  // Sequence 3 -> 10 with only accepted datagrams counted: 6 missing numbers.
  CHECK(after.sequence_gaps == 6);
  CHECK(history.lookup(static_cast<double>(t0 + 110 * kMs) * 1e-9).pose.position_m.x() == Approx(2.5).margin(1e-6));

  const auto before_stop = std::chrono::steady_clock::now();
  receiver.stop();
  const auto stop_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before_stop).count();
  INFO("stop took " << stop_ms << " ms");
  CHECK(stop_ms < 100.0);
}

TEST_CASE("CLOCK_REALTIME stamps are moved to the monotonic time line", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryReceiver receiver(loopback_any_port(), history);  // not started: the test is the writer
  const std::int64_t receipt_monotonic_ns = 50'000 * kMs;        // 50 s after boot
  const std::int64_t receipt_realtime_ns = 1'700'000'000'000 * kMs;
  const auto sent = datagram(1, receipt_realtime_ns - 20 * kMs, {1, 0, 0}, 0.0, TRAVD_ODOM_FLAG_REALTIME);
  receiver.handle_datagram(sent, receipt_monotonic_ns, receipt_realtime_ns);
  REQUIRE(receiver.counters().accepted == 1);
  CHECK(receiver.counters().realtime_stamped == 1);
  CHECK(receiver.counters().newest_measurement_ns == static_cast<std::uint64_t>(receipt_monotonic_ns - 20 * kMs));
  const auto on_sample = history.lookup(static_cast<double>(receipt_monotonic_ns - 20 * kMs) * 1e-9);
  CHECK(on_sample.fit == PoseFit::kInterpolated);
  CHECK(on_sample.pose.position_m.x() == 1.0);

  // The same stamp without the flag is 1.7e9 s in the future: refused.
  const auto unflagged = datagram(2, receipt_realtime_ns, {2, 0, 0}, 0.0);
  receiver.handle_datagram(unflagged, receipt_monotonic_ns + 10 * kMs, receipt_realtime_ns + 10 * kMs);
  CHECK(receiver.counters().bad_timestamp == 1);
  CHECK(receiver.counters().accepted == 1);
}

TEST_CASE("stop() returns quickly when nothing arrives, and the thread can restart", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryReceiver receiver(loopback_any_port(), history);
  for (int round = 0; round < 3; ++round) {
    receiver.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto before = std::chrono::steady_clock::now();
    receiver.stop();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before).count();
    INFO("round " << round << ": stop took " << ms << " ms");
    CHECK(ms < 100.0);
  }
  // Still receiving after a restart.
  receiver.start();
  LoopbackSender sender(receiver.bound_port());
  REQUIRE(sender.send(datagram(1, monotonic_now_ns(), {0, 0, 0}, 0.0)));
  CHECK(wait_for([&] { return receiver.counters().accepted == 1; }));
}

// The pipeline thread reads the history while the receiver thread inserts
// (run under TSan too). The sender moves along x at 1 m/s with stamps on the
// real clock, so every trustworthy answer must have x == its time offset.
TEST_CASE("lookups while the receiver thread inserts", "[udp_odometry][concurrency]") {
  PoseHistory history(history_config());
  UdpOdometryReceiver receiver(loopback_any_port(), history);
  receiver.start();
  LoopbackSender sender(receiver.bound_port());
  const std::int64_t t0 = monotonic_now_ns() - 500 * kMs;
  constexpr int kDatagrams = 400;
  std::atomic<bool> sent_all{false};
  std::thread sending([&] {
    for (int k = 0; k < kDatagrams; ++k) {
      const std::int64_t t = t0 + k * kMs;
      (void)sender.send(datagram(static_cast<std::uint32_t>(k), t, {static_cast<double>(k) * 1e-3, 0, 0}, 0.0));
      if (k % 8 == 7) {
        std::this_thread::sleep_for(std::chrono::microseconds(500));
        // At most 16 in flight: on a loaded machine the receiver may not run
        // for a while, and a full socket buffer would drop datagrams (the
        // kernel's choice, not the receiver's; tested with SO_RXQ_OVFL).
        const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (receiver.counters().datagrams + 16 < static_cast<std::uint64_t>(k + 1) &&
               std::chrono::steady_clock::now() < limit) {
          std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
      }
    }
    sent_all.store(true);
  });
  long trustworthy = 0, wrong = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  // The end test comes after a lookup: a reader that a loaded machine starts
  // only once everything is in still makes its lookups (else trustworthy
  // stays 0 and the test fails by scheduling luck).
  while (std::chrono::steady_clock::now() < deadline) {
    const auto c = receiver.counters();
    const bool all_in = sent_all.load() && c.datagrams >= static_cast<std::uint64_t>(kDatagrams);
    if (all_in && trustworthy > 0) break;
    if (c.newest_measurement_ns == 0) continue;
    const double t_s = (static_cast<double>(c.newest_measurement_ns) - 0.5e6) * 1e-9;
    const auto result = history.lookup(t_s);
    if (!result.trustworthy()) continue;
    ++trustworthy;
    const double expected_x = t_s - static_cast<double>(t0) * 1e-9;
    if (std::abs(result.pose.position_m.x() - expected_x) > 1e-6) ++wrong;
  }
  sending.join();
  REQUIRE(wait_for([&] { return receiver.counters().datagrams == static_cast<std::uint64_t>(kDatagrams); }));
  receiver.stop();
  CHECK(wrong == 0);
  CHECK(trustworthy > 0);
  CHECK(receiver.counters().accepted == static_cast<std::uint64_t>(kDatagrams));
}

TEST_CASE("datagrams with a valid CRC but an impossible pose are refused and counted", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryConfig config = loopback_any_port();
  config.max_position_m = 1000.0;
  config.max_odometry_speed_mps = 2.0;
  config.max_odometry_turn_rate_deg_s = 90.0;
  UdpOdometryReceiver receiver(config, history);  // not started: the test is the writer
  const std::int64_t now_ns = 50'000 * kMs;
  auto handle = [&](std::uint32_t sequence, std::int64_t t_ns, const Eigen::Vector3d& p, double yaw) {
    receiver.handle_datagram(datagram(sequence, t_ns, p, yaw), now_ns, now_ns);
  };
  handle(1, now_ns - 900 * kMs, {1e300, 0, 0}, 0.0);  // nothing accepted yet: the position alone
  CHECK(receiver.refusing());
  handle(2, now_ns - 900 * kMs, {0, -1e6, 0}, 0.0);
  handle(3, now_ns - 900 * kMs, {0, 0, 1000.5}, 0.0);
  handle(4, now_ns - 800 * kMs, {10, 20, 0}, 0.0);  // the first plausible one
  CHECK_FALSE(receiver.refusing());
  handle(5, now_ns - 700 * kMs, {10.3, 20, 0}, 0.0);        // 3 m/s > 2 m/s + 5 cm
  handle(6, now_ns - 700 * kMs, {10, 20, 0}, 30 * kDeg);   // 300 deg/s > 90 deg/s + 2 deg
  CHECK(receiver.refusing());
  handle(7, now_ns - 650 * kMs, {10.2, 20, 0}, 10 * kDeg);  // 1.3 m/s and 67 deg/s since sample 4
  CHECK_FALSE(receiver.refusing());
  // A relocalised base (5 m away) is taken once 5 m at 2 m/s has become possible.
  handle(8, now_ns - 500 * kMs, {15.2, 20, 0}, 10 * kDeg);
  handle(9, now_ns + 2000 * kMs, {15.2, 20, 0}, 10 * kDeg);  // beyond the 1 s skew: bad_timestamp
  handle(10, now_ns + 900 * kMs, {15.2, 20, 0}, 10 * kDeg);  // 1.55 s after sample 7: 3.15 m allowed
  handle(11, now_ns + 950 * kMs, {15.2, 20, 0}, 10 * kDeg);
  receiver.handle_datagram(datagram(12, now_ns + 2000 * kMs, {15.2, 20, 0}, 10 * kDeg), now_ns + 2500 * kMs,
                           now_ns + 2500 * kMs);  // 2.65 s after sample 7 (5.35 m allowed): accepted

  const OdometryReceiverCounters c = receiver.counters();
  CHECK(c.datagrams == 12);
  CHECK(c.implausible_position == 3);
  CHECK(c.implausible_motion == 5);  // 5, 6, 8, 10, 11
  CHECK(c.bad_timestamp == 1);
  CHECK(c.accepted == 3);            // 4, 7, 12
  CHECK(c.sequence_gaps == 1);       // only 9, refused before its pose was known
  CHECK(c.rejected() == 9);
  CHECK_FALSE(c.refusing);
  CHECK(history.counters().inserted == 3);
  // Nothing implausible reached the history.
  const PoseLookup newest = history.lookup(static_cast<double>(now_ns + 2000 * kMs) * 1e-9);
  CHECK(newest.pose.position_m.x() == Approx(15.2).margin(1e-9));
  const PoseLookup between = history.lookup(static_cast<double>(now_ns - 725 * kMs) * 1e-9);
  REQUIRE(between.fit == PoseFit::kInterpolated);
  CHECK(between.pose.position_m.x() == Approx(10.1).margin(1e-9));
}

TEST_CASE("datagrams the kernel drops under a flood are counted (SO_RXQ_OVFL)", "[udp_odometry]") {
  PoseHistory history(history_config());
  UdpOdometryConfig config = loopback_any_port();
  config.max_receipt_skew_s = 600.0;  // a loaded machine may take long to drain the queue
  UdpOdometryReceiver receiver(config, history);
  LoopbackSender sender(receiver.bound_port());
  // The receiver thread is not running yet, so the socket's buffer fills
  // whatever the machine's load: the kernel must drop some of these.
  constexpr std::uint32_t kFlood = 20000;
  std::uint32_t sent = 0;
  const std::int64_t t0 = monotonic_now_ns();
  for (std::uint32_t i = 1; i <= kFlood; ++i) {
    if (sender.send(datagram(i, t0 + static_cast<std::int64_t>(i) * 1000, {0, 0, 0}, 0.0))) ++sent;
  }
  receiver.start();
  // One more after the flood: once it is read, everything sent before it
  // was read or dropped, and it carries the drop count. It may itself meet
  // a queue still full, so it is repeated until one is read.
  bool drained = false;
  for (std::uint32_t k = 1; k <= 200 && !drained; ++k) {
    const std::int64_t stamp_ns = t0 + static_cast<std::int64_t>(kFlood + k) * 1000;
    if (sender.send(datagram(kFlood + k, stamp_ns, {0, 0, 0}, 0.0))) ++sent;
    drained = wait_for([&] { return receiver.counters().newest_measurement_ns == static_cast<std::uint64_t>(stamp_ns); },
                       std::chrono::milliseconds(200));
  }
  REQUIRE(drained);
  receiver.stop();
  const OdometryReceiverCounters c = receiver.counters();
  INFO("sent " << sent << ", read " << c.datagrams << ", kernel drops " << c.kernel_drops);
  CHECK(c.kernel_drops > 0);
  CHECK(c.datagrams + c.kernel_drops == sent);
  // The drops are also seen as gaps in the sequence numbers.
  CHECK(c.sequence_gaps == c.kernel_drops);
}
