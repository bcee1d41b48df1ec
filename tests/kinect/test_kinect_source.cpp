// KinectSource against the real libfreenect (no Kinect attached: the
// reconnect path) and, end to end, against Debian's fakenect: the visible
// tests write a dump and re-run this executable with LD_LIBRARY_PATH pointing
// at the shim and FAKENECT_PATH at the dump, selecting one hidden
// "fakenect child" test, which does the checking inside the shim process.
#include <catch2/catch.hpp>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "fakenect_dump_writer.hpp"
#include "kinect/fakenect_dump.hpp"
#include "kinect/kinect_source.hpp"

extern char** environ;

using namespace travd::kinect;
using travd::test::FakenectScene;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename Predicate>
bool wait_until(Predicate done, double timeout_s) {
  const double deadline = now_s() + timeout_s;
  while (!done()) {
    if (now_s() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// Runs this executable's hidden test test_name under fakenect; returns its
// exit status (-1 if it did not exit normally). dump_dir empty: FAKENECT_PATH unset.
int run_fakenect_child(const std::string& test_name, const std::string& dump_dir) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "LD_LIBRARY_PATH=", 16) == 0 || std::strncmp(*e, "FAKENECT_PATH=", 14) == 0) continue;
    env_strings.emplace_back(*e);
  }
  env_strings.emplace_back(std::string("LD_LIBRARY_PATH=") + TRAVD_FAKENECT_DIR);
  if (!dump_dir.empty()) env_strings.emplace_back("FAKENECT_PATH=" + dump_dir);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);

  std::string exe = "/proc/self/exe";
  std::string name = test_name;
  std::string warn = "--warn";
  std::string no_tests = "NoTests";
  std::vector<char*> argv{exe.data(), name.data(), warn.data(), no_tests.data(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), envp.data()) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

KinectSourceConfig fast_config() {
  KinectSourceConfig config;
  config.initial_backoff_s = 0.05;
  config.max_backoff_s = 0.2;
  config.stall_timeout_s = 1.0;
  config.events_timeout_s = 0.02;
  return config;
}

double expected_plane_depth_m(const FakenectScene& scene) {
  return 1.0 / (scene.plane_raw() * -0.0030711016 + 3.3309495161);
}

}  // namespace

TEST_CASE("KinectSource refuses configs out of range", "[unit]") {
  auto bad = [](auto edit) {
    KinectSourceConfig config;
    edit(config);
    return config;
  };
  CHECK_NOTHROW(KinectSource(KinectSourceConfig{}));
  CHECK_THROWS_AS(KinectSource(bad([](auto& c) { c.initial_backoff_s = 0.0; })), std::invalid_argument);
  CHECK_THROWS_AS(KinectSource(bad([](auto& c) { c.initial_backoff_s = 10.0; })), std::invalid_argument);
  CHECK_THROWS_AS(KinectSource(bad([](auto& c) { c.pool_size = 1; })), std::invalid_argument);
  CHECK_THROWS_AS(KinectSource(KinectSourceConfig{}, {9.0, 8.0}), std::invalid_argument);
  CHECK_THROWS_AS(KinectSource(bad([](auto& c) { c.events_timeout_s = std::nan(""); })), std::invalid_argument);
}

TEST_CASE("without a Kinect the source retries with exponential back-off and stops promptly", "[kinect]") {
  REQUIRE_FALSE(fakenect_loaded());
  KinectSourceConfig config;
  config.initial_backoff_s = 0.02;
  config.max_backoff_s = 0.08;
  KinectSource source(config);
  const double start_s = now_s();
  source.start();
  // Attempts 1..5 are separated by waits of 0.02, 0.04, 0.08, 0.08 s.
  REQUIRE(wait_until([&] { return source.status().connect_attempts >= 5; }, 3.0));
  const double elapsed_s = now_s() - start_s;
  const KinectStatus status = source.status();
  CHECK(elapsed_s >= 0.02 + 0.04 + 0.08 + 0.08 - 0.005);
  CHECK(status.connect_failures >= 4);
  CHECK(status.connection_losses == 0);
  CHECK(status.frames_received == 0);
  CHECK(status.backoff_s == Approx(0.08));
  CHECK((status.last_fault == KinectFault::kOpenFailed || status.last_fault == KinectFault::kInitFailed));
  CHECK(status.state != KinectState::kStreaming);
  KinectFrame frame;
  CHECK_FALSE(source.try_pop(frame));

  config.initial_backoff_s = config.max_backoff_s = 30.0;
  KinectSource patient(config);
  patient.start();
  REQUIRE(wait_until([&] { return patient.status().state == KinectState::kDisconnected; }, 2.0));
  const double stop_start_s = now_s();
  patient.stop();
  CHECK(now_s() - stop_start_s < 0.5);
  CHECK(patient.status().state == KinectState::kStopped);
}

TEST_CASE("fakenect: frames in metres, accelerometer and end-of-dump back-off", "[kinect]") {
  travd::test::ScratchDir dir;
  FakenectScene scene;
  travd::test::write_fakenect_dump(dir.path(), scene);
  CHECK(run_fakenect_child("fakenect child plays the dump", dir.path()) == 0);
}

TEST_CASE("fakenect: a bad dump or a missing FAKENECT_PATH is an InputError, not exit(1)", "[kinect]") {
  travd::test::ScratchDir dir;
  FakenectScene scene;
  scene.depth_frames = 2;
  const auto lines = travd::test::write_fakenect_dump(dir.path(), scene);
  std::filesystem::remove(dir.path() + "/" + lines.back());
  CHECK(run_fakenect_child("fakenect child refuses the dump", dir.path()) == 0);
  CHECK(run_fakenect_child("fakenect child refuses the dump", "") == 0);
}

// ---- hidden: run only inside the fakenect child process ----

TEST_CASE("fakenect child plays the dump", "[.][fakenect_child]") {
  REQUIRE(fakenect_loaded());
  const FakenectScene scene;  // the parent wrote the default scene
  const double plane_m = expected_plane_depth_m(scene);
  const double step_m = 1.0 / ((scene.plane_raw() + 1) * -0.0030711016 + 3.3309495161) - plane_m;
  REQUIRE(std::abs(plane_m - scene.plane_depth_m) <= 0.5 * step_m);

  KinectSource source(fast_config());
  source.start();
  std::vector<double> receive_times_s;
  KinectFrame frame;
  const double deadline_s = now_s() + 5.0;
  while (static_cast<int>(receive_times_s.size()) < scene.depth_frames && now_s() < deadline_s) {
    if (!source.try_pop(frame)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    const int i = static_cast<int>(receive_times_s.size());
    INFO("frame " << i);
    receive_times_s.push_back(frame.receive_time_s);
    REQUIRE(frame.depth != nullptr);
    REQUIRE(frame.depth->width_px == 640);
    REQUIRE(frame.depth->height_px == 480);
    CHECK(frame.sequence == static_cast<std::uint64_t>(i));
    CHECK(frame.device_timestamp == scene.first_timestamp + static_cast<std::uint32_t>(i));
    CHECK(frame.depth->at(0, 0) == 0.0f);
    CHECK(frame.depth->at(639, scene.invalid_rows - 1) == 0.0f);
    CHECK(frame.depth->at(0, scene.invalid_rows) == Approx(plane_m).epsilon(1e-6));
    CHECK(frame.depth->at(320, 240) == Approx(plane_m).epsilon(1e-6));
    CHECK(frame.depth->at(639, 479) == Approx(plane_m).epsilon(1e-6));
    REQUIRE(frame.accel_valid);
    const double per_count = 9.80665 / 819.0;
    CHECK(frame.accel_mps2.x() == Approx(scene.accel_counts[0] * per_count));
    CHECK(frame.accel_mps2.y() == Approx(scene.accel_counts[1] * per_count));
    CHECK(frame.accel_mps2.z() == Approx(scene.accel_counts[2] * per_count));
    source.release(frame);
  }
  REQUIRE(static_cast<int>(receive_times_s.size()) == scene.depth_frames);
  const double last_frame_s = receive_times_s.back();
  // fakenect paces by the records' time fields.
  const double span_s = last_frame_s - receive_times_s.front();
  const double recorded_span_s = (scene.depth_frames - 1) * scene.frame_period_s;
  CHECK(span_s >= 0.9 * recorded_span_s);
  CHECK(span_s <= recorded_span_s + 0.5);

  // End of dump: a loss, then reconnects that fail at once, spaced by the
  // back-off 0.05, 0.1, 0.2, 0.2 s.
  REQUIRE(wait_until([&] { return source.status().connect_failures >= 3; }, 3.0));
  const KinectStatus status = source.status();
  CHECK(now_s() - last_frame_s >= 0.05 + 0.1 + 0.2 - 0.01);
  CHECK(status.connection_losses == 1);
  CHECK(status.last_fault == KinectFault::kEventsFailed);
  CHECK(status.frames_received == static_cast<std::uint64_t>(scene.depth_frames));
  CHECK(status.frames_dropped == 0);
  CHECK(status.state != KinectState::kStreaming);
  CHECK_FALSE(source.try_pop(frame));
  source.stop();
  CHECK(source.status().state == KinectState::kStopped);
}

TEST_CASE("fakenect child refuses the dump", "[.][fakenect_child]") {
  REQUIRE(fakenect_loaded());
  KinectSource source(fast_config());
  const char* dump_dir = std::getenv(kFakenectPathVariable);
  if (dump_dir == nullptr) {
    CHECK_THROWS_WITH(source.start(), Catch::StartsWith("FAKENECT_PATH: not set"));
  } else {
    CHECK_THROWS_WITH(source.start(), Catch::StartsWith(std::string(dump_dir) + "/INDEX.txt:3: cannot open"));
  }
  CHECK(source.status().state == KinectState::kStopped);
}
