// The daemon's pipeline in-process: steady-state allocations, drop policy,
// staleness, stop, and the watchdog's notion of progress.
//
// The depth frames come from MemoryDepthSource below: a camera at 0.55 m
// looking 20 deg down at a floor with a box, moving forward with a ground
// truth pose, frames rendered once at start. It is a real DepthSource (the
// daemon's own interface), so everything downstream of acquisition is the
// daemon's production code.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <pthread.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "config/config.hpp"
#include "daemon/daemon.hpp"
#include "daemon/depth_source.hpp"
#include "travd_version.h"
#include "support/counting_allocator.hpp"
#include "travd/travd_shm.h"
#include "core/angles.hpp"

using namespace std::chrono_literals;
using travd::TravdConfig;
using travd::daemon::Daemon;
using travd::daemon::DepthSource;
using travd::daemon::FrameSlot;
using travd::daemon::NextResult;

namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// Floor z = 0 with a 0.2 m box 1.2 m ahead, seen from a camera at height
// 0.55 m pitched 20 deg down, moving along +x.
struct Scene {
  travd::Intrinsics intrinsics = travd::Intrinsics::kinect_default(kWidth, kHeight);

  static travd::CameraToMap camera_pose(double x_m) {
    const double pitch = travd::radians_from_degrees(20.0);
    // Camera optical axes in the map: z forward-and-down, x right (= -map y), y down.
    const Eigen::Vector3d forward(std::cos(pitch), 0.0, -std::sin(pitch));
    const Eigen::Vector3d right(0.0, -1.0, 0.0);
    const Eigen::Vector3d down = forward.cross(right);
    travd::CameraToMap t = travd::CameraToMap::Identity();
    t.linear().col(0) = right;
    t.linear().col(1) = down;
    t.linear().col(2) = forward;
    t.translation() = Eigen::Vector3d(x_m, 0.0, 0.55);
    return t;
  }

  // Ray cast against the floor and the box's top and front face.
  travd::DepthImage render(const travd::CameraToMap& pose) const {
    travd::DepthImage depth;
    depth.resize(kWidth, kHeight);
    const Eigen::Vector3d origin = pose.translation();
    for (int v = 0; v < kHeight; ++v) {
      for (int u = 0; u < kWidth; ++u) {
        const Eigen::Vector3d ray_cam((u - intrinsics.cx_px) / intrinsics.fx_px,
                                      (v - intrinsics.cy_px) / intrinsics.fy_px, 1.0);
        const Eigen::Vector3d ray = pose.linear() * ray_cam;
        double best = std::numeric_limits<double>::infinity();
        if (ray.z() < 0.0) best = -origin.z() / ray.z();  // floor
        // Box: x in [1.2, 1.5], y in [-0.3, 0.3], z in [0, 0.2].
        if (ray.x() > 0.0) {
          const double t = (1.2 - origin.x()) / ray.x();
          const Eigen::Vector3d p = origin + t * ray;
          if (t > 0.0 && std::abs(p.y()) <= 0.3 && p.z() >= 0.0 && p.z() <= 0.2) best = std::min(best, t);
        }
        if (ray.z() < 0.0) {
          const double t = (0.2 - origin.z()) / ray.z();
          const Eigen::Vector3d p = origin + t * ray;
          if (p.x() >= 1.2 && p.x() <= 1.5 && std::abs(p.y()) <= 0.3) best = std::min(best, t);
        }
        // Depth is z in the camera frame = t for a ray with unit z.
        if (std::isfinite(best) && best < 4.5) {
          depth.depth_m[static_cast<std::size_t>(v) * kWidth + static_cast<std::size_t>(u)] = static_cast<float>(best);
        }
      }
    }
    return depth;
  }
};

// Frames rendered once; next() copies one into the slot (like the Kinect
// source's copy out of the driver pool), so acquisition itself allocates nothing.
class MemoryDepthSource final : public DepthSource {
 public:
  struct Options {
    int frames_to_serve = -1;  // then kNothing forever; -1 = endless
    bool paced = true;         // 30 Hz; false: as fast as the pipeline takes frames
    bool upside_down_gravity = false;  // what a wrongly mapped accelerometer reports
    bool streaming_after_last = false;  // a camera that streams but delivers nothing more
    // Frames stamped this long before they are handed over: a replay running
    // behind its recording's schedule.
    std::chrono::nanoseconds arrival_lag{0};
  };
  explicit MemoryDepthSource(Options options) : options_(options) {
    const Scene scene;
    for (int i = 0; i < kDistinctFrames; ++i) {
      const travd::CameraToMap pose = Scene::camera_pose(0.01 * i);
      poses_.push_back(pose);
      frames_.push_back(scene.render(pose));
    }
    const Eigen::Vector3d gravity_map(0.0, 0.0, -9.81);
    gravity_cam_ = poses_[0].linear().transpose() * gravity_map;
    if (options_.upside_down_gravity) gravity_cam_ = -gravity_cam_;
  }

  [[nodiscard]] travd::Intrinsics intrinsics() const override { return Scene{}.intrinsics; }
  void start() override { next_due_ns_ = travd::daemon::monotonic_now_ns(); }
  void stop() override {}
  NextResult next(FrameSlot& slot, std::chrono::nanoseconds timeout) noexcept override {
    if (hang_.load()) {  // a driver call that never returns
      inside_hang_.store(true);
      while (hang_.load()) std::this_thread::sleep_for(1ms);
      inside_hang_.store(false);
    }
    if (options_.frames_to_serve >= 0 && served_.load() >= options_.frames_to_serve) {
      std::this_thread::sleep_for(timeout);
      return NextResult::kNothing;
    }
    if (options_.paced) {
      const std::int64_t now = travd::daemon::monotonic_now_ns();
      if (next_due_ns_ > now + timeout.count()) {
        std::this_thread::sleep_for(timeout);
        return NextResult::kNothing;
      }
      if (next_due_ns_ > now) std::this_thread::sleep_for(std::chrono::nanoseconds(next_due_ns_ - now));
      next_due_ns_ += 33'333'333;
    }
    const auto i = static_cast<std::size_t>(served_.load() % kDistinctFrames);
    std::copy(frames_[i].depth_m.begin(), frames_[i].depth_m.end(), slot.depth.depth_m.begin());
    slot.capture_time_ns = travd::daemon::monotonic_now_ns() - options_.arrival_lag.count();
    slot.arrival_time_ns = slot.capture_time_ns;
    slot.gravity_cam = gravity_cam_;
    slot.ground_truth = poses_[i];
    if (absurd_.load()) slot.ground_truth->translation().x() = 1e300;
    served_.fetch_add(1);
    return NextResult::kFrame;
  }
  [[nodiscard]] bool streaming() const noexcept override {
    return options_.frames_to_serve < 0 || options_.streaming_after_last || served_.load() < options_.frames_to_serve;
  }
  [[nodiscard]] nlohmann::json status() const override { return {{"kind", "memory"}, {"served", served_.load()}}; }
  [[nodiscard]] const char* name() const noexcept override { return "memory"; }

  void hang(bool on) { hang_.store(on); }
  // While on, frames carry a ground truth 1e300 m away: a pose no map window
  // can be placed at. Switched by the test, not by a frame count, because
  // a slow (sanitised) pipeline drops most frames under its kNewest policy.
  void absurd(bool on) { absurd_.store(on); }
  [[nodiscard]] bool inside_hang() const { return inside_hang_.load(); }

 private:
  static constexpr int kDistinctFrames = 8;
  Options options_;
  std::vector<travd::DepthImage> frames_;
  std::vector<travd::CameraToMap> poses_;
  Eigen::Vector3d gravity_cam_;
  std::int64_t next_due_ns_ = 0;
  std::atomic<int> served_{0};
  std::atomic<bool> hang_{false};
  std::atomic<bool> inside_hang_{false};
  std::atomic<bool> absurd_{false};
};

TravdConfig test_config(const std::string& shm_name) {
  TravdConfig c;
  c.pose.source = travd::pose::PoseSourceKind::kReplay;  // the memory source carries ground truth
  c.daemon.input_stale_s = 0.3;
  c.shm.name = shm_name;
  c.shm.width_cells = 128;
  c.shm.height_cells = 128;
  c.status.enabled = false;
  c.udp.enabled = false;
  return c;
}

std::string unique_shm_name(const char* what) {
  return std::string("/travd_pipeline_") + what + "_" + std::to_string(getpid());
}

std::uint64_t frames_processed(Daemon& daemon) { return daemon.status()["frames"]["processed"].get<std::uint64_t>(); }

// Waits (housekeeping as the main loop would) until pred holds; false on
// timeout. pred may take the housekeeping result.
template <typename Pred>
bool run_until(Daemon& daemon, Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const travd::daemon::HousekeepingResult result = daemon.housekeeping();
    if constexpr (std::is_invocable_v<Pred, const travd::daemon::HousekeepingResult&>) {
      if (pred(result)) return true;
    } else {
      if (pred()) return true;
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

bool on_pipeline_thread() {
  char name[16] = {};
  pthread_getname_np(pthread_self(), name, sizeof name);
  return std::strncmp(name, "travd-acquire", 16) == 0 || std::strncmp(name, "travd-normals", 16) == 0 ||
         std::strncmp(name, "travd-label", 16) == 0 || std::strncmp(name, "travd-fuse", 16) == 0;
}

// A read-only mapping of the daemon's segment, like a controller's.
class ShmReader {
 public:
  explicit ShmReader(const std::string& name) {
    const int fd = shm_open(name.c_str(), O_RDONLY, 0);
    REQUIRE(fd >= 0);
    struct stat st {};
    REQUIRE(fstat(fd, &st) == 0);
    size_ = static_cast<std::size_t>(st.st_size);
    base_ = mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd, 0);
    close(fd);
    REQUIRE(base_ != MAP_FAILED);
    copy_.resize(size_);
  }
  ~ShmReader() { munmap(base_, size_); }
  ShmReader(const ShmReader&) = delete;
  ShmReader& operator=(const ShmReader&) = delete;
  // A consistent copy's header (retries while the writer is mid-publish).
  // The retries pause and are bounded by time, not by a count: under a
  // sanitizer on a loaded machine one publish can outlast a thousand
  // back-to-back attempts.
  travd_shm_header header() {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    do {
      if (travd_shm_read(base_, copy_.data(), copy_.size()) == 0) {
        travd_shm_header h;
        std::memcpy(&h, copy_.data(), sizeof h);
        return h;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    } while (std::chrono::steady_clock::now() < deadline);
    FAIL("no consistent shm read in 10 s");
    return {};
  }

 private:
  void* base_ = nullptr;
  std::size_t size_ = 0;
  std::vector<unsigned char> copy_;
};

}  // namespace

TEST_CASE("pipeline: no heap allocation on the stage threads in steady state", "[daemon][pipeline]") {
  const std::string shm = unique_shm_name("alloc");
  TravdConfig config = test_config(shm);
  config.udp.enabled = true;  // the UDP encoder and sender are on the fuse thread too
  config.udp.port = 47391;    // nobody listens: refused sends are counted, which must not allocate either
  Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(MemoryDepthSource::Options{}));
  daemon.start();
  // Warm-up: buffers reach their working size over the first frames.
  // (Timeouts are generous: the suite also runs this on an unoptimised ASan build.)
  REQUIRE(run_until(daemon, [&] { return frames_processed(daemon) >= 15; }, 120s));
  travd::test::g_count_if.store(&on_pipeline_thread);
  const long before = travd::test::allocation_count();
  const std::uint64_t processed_before = frames_processed(daemon);
  REQUIRE(run_until(daemon, [&] { return frames_processed(daemon) >= processed_before + 30; }, 120s));
  const long allocations = travd::test::allocation_count() - before;
  travd::test::g_count_if.store(nullptr);
  daemon.stop();
  INFO("frames in the counted window: " << frames_processed(daemon) - processed_before);
  CHECK(allocations == 0);
}

TEST_CASE("pipeline: the counting filter sees allocations on a pipeline-named thread", "[daemon][pipeline]") {
  // Guards the test above against a filter that can never count.
  travd::test::g_count_if.store(&on_pipeline_thread);
  const long before = travd::test::allocation_count();
  std::thread t([] {
    pthread_setname_np(pthread_self(), "travd-label");
    auto* p = new std::vector<int>(100);
    delete p;
  });
  t.join();
  const long counted = travd::test::allocation_count() - before;
  travd::test::g_count_if.store(nullptr);
  CHECK(counted >= 1);
}

TEST_CASE("pipeline: a flood of frames is thinned to the newest, and counted", "[daemon][pipeline]") {
  const std::string shm = unique_shm_name("flood");
  TravdConfig config = test_config(shm);
  MemoryDepthSource::Options options;
  options.paced = false;  // acquisition (a copy) outruns normals (several ms): stages must drop
  Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
  daemon.start();
  REQUIRE(run_until(daemon, [&] { return frames_processed(daemon) >= 30; }, 120s));
  const nlohmann::json status = daemon.status();
  daemon.stop();
  const auto acquired = status["frames"]["acquired"].get<std::uint64_t>();
  const auto processed = status["frames"]["processed"].get<std::uint64_t>();
  const auto dropped = status["frames"]["dropped"].get<std::uint64_t>();
  INFO(status.dump());
  CHECK(dropped > 0);
  // Every acquired frame is accounted for: fused, dropped, or still in flight.
  CHECK(processed + dropped + status["frames"]["in_flight"].get<std::uint64_t>() >= acquired);
  // Dropping keeps the map fresh: a frame waits for at most the one in front
  // of it, so arrival-to-publish stays within a few stage times. Processing
  // a backlog in order would cost up to a pool's worth (6) of normals times.
  // (A ratio of times measured in the same run, so it holds on a slow or
  // sanitized build too.)
  double stage_sum_ms = 0.0;
  for (const char* stage : {"acquire", "normals", "label", "fuse"}) {
    stage_sum_ms += status["stages"][stage]["p50_ms"].get<double>();
  }
  const double p50_ms = status["latency"]["arrival_to_publish"]["p50_ms"].get<double>();
  CHECK(p50_ms < 4.0 * stage_sum_ms);
}

TEST_CASE("pipeline: stale input is republished as degraded; stop freezes the shm map", "[daemon][pipeline]") {
  const std::string shm = unique_shm_name("stale");
  TravdConfig config = test_config(shm);
  MemoryDepthSource::Options options;
  options.frames_to_serve = 15;
  Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
  daemon.start();
  // All 15 frames through the pipeline (fused or dropped), none in flight.
  REQUIRE(run_until(daemon, [&] {
    const nlohmann::json f = daemon.status()["frames"];
    return f["acquired"] == 15 && f["in_flight"] <= 1;  // the acquisition's empty claimed slot
  }, 120s));
  ShmReader reader(shm);
  // Once the 15 frames are through and input_stale_s (0.3 s) has passed, the
  // last map keeps being republished, flagged, so a controller sees it at once.
  REQUIRE(run_until(daemon, [&] { return (reader.header().degraded_bits & TRAVD_SHM_DEGRADED_INPUT_STALE) != 0; }, 5s));
  const travd_shm_header stale = reader.header();
  std::this_thread::sleep_for(400ms);
  const travd_shm_header later = reader.header();
  CHECK(later.map_sequence > stale.map_sequence);
  CHECK(later.capture_time_ns == stale.capture_time_ns);  // same map, same frame
  CHECK(later.publish_time_ns > stale.publish_time_ns);
  CHECK(later.count_traversable > 0);
  CHECK(later.count_non_traversable > 0);  // the box
  const nlohmann::json status = daemon.status();
  CHECK(status["degraded"]["reasons"].dump().find("input_stale") != std::string::npos);
  // Which build wrote this: the status document and the shm header say it.
  CHECK(status["version"] == TRAVD_VERSION_FULL);
  CHECK(later.writer_version == TRAVD_VERSION_WORD);

  const auto t0 = std::chrono::steady_clock::now();
  daemon.stop();
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(stop_s < 1.0);
  const travd_shm_header frozen = reader.header();  // consistent (even sequence) or header() fails
  CHECK((frozen.degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0);
  CHECK(frozen.map_sequence >= later.map_sequence);
  // The name is gone (a restarted daemon creates a fresh segment), the mapping stays valid.
  CHECK(shm_open(shm.c_str(), O_RDONLY, 0) == -1);
}

TEST_CASE("pipeline: progress stops when a stage thread hangs", "[daemon][pipeline]") {
  const std::string shm = unique_shm_name("hang");
  TravdConfig config = test_config(shm);
  auto owned = std::make_unique<MemoryDepthSource>(MemoryDepthSource::Options{});
  MemoryDepthSource* source = owned.get();
  Daemon daemon(config, travd::to_toml(config), std::move(owned));
  daemon.start();
  const auto progress = [](const travd::daemon::HousekeepingResult& r) { return r.progress; };
  REQUIRE(run_until(daemon, progress, 5s));
  source->hang(true);
  // The acquisition thread gets stuck at its next call into the source
  // (after finishing the frame in hand, or after waiting for a free slot).
  REQUIRE(run_until(daemon, [&] { return source->inside_hang(); }, 60s));
  // One more report may still count the stuck thread's last iteration before
  // it hung, once the other threads have each gone round (a slow build can
  // be inside one frame for a while); after that one, nothing can.
  (void)run_until(daemon, progress, 3s);
  int progress_reports = 0;
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(50ms);
    progress_reports += daemon.housekeeping().progress ? 1 : 0;
  }
  CHECK(progress_reports == 0);  // no WATCHDOG=1 would be sent: systemd restarts a stuck daemon
  source->hang(false);
  CHECK(run_until(daemon, progress, 5s));
  daemon.stop();
}

TEST_CASE("pipeline: gravity the mount cannot have is not used, and the map says so", "[daemon][pipeline]") {
  // Upside-down gravity with ground-truth poses: frames are still placed by
  // their pose, but the map is flagged and the gravity refused.
  {
    const std::string shm = unique_shm_name("upside_down");
    TravdConfig config = test_config(shm);
    MemoryDepthSource::Options options;
    options.upside_down_gravity = true;
    Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
    daemon.start();
    REQUIRE(run_until(daemon, [&] { return frames_processed(daemon) >= 5; }, 120s));
    const nlohmann::json status = daemon.status();
    daemon.stop();
    INFO(status.dump());
    const nlohmann::json& gravity = status["gravity"];
    CHECK(gravity["implausible_frames"].get<std::uint64_t>() >= 5);
    CHECK(gravity["in_use"]["verdict"] == "upside_down");
    CHECK(gravity["in_use"]["used"] == false);
    CHECK(std::abs(gravity["in_use"]["roll_deg"].get<double>()) > 170.0);
    const auto& reasons = status["degraded"]["reasons"];
    CHECK(std::find(reasons.begin(), reasons.end(), nlohmann::json("pose_unreliable")) != reasons.end());
    CHECK(status["frames"]["unreliable_pose"].get<std::uint64_t>() >= 5);
  }
  // Without poses gravity is all that levels the map: no frame is fused.
  {
    const std::string shm = unique_shm_name("upside_down_none");
    TravdConfig config = test_config(shm);
    config.pose.source = travd::pose::PoseSourceKind::kNone;
    MemoryDepthSource::Options options;
    options.upside_down_gravity = true;
    Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
    daemon.start();
    REQUIRE(run_until(daemon, [&] { return daemon.status()["frames"]["without_pose"].get<std::uint64_t>() >= 5; }, 120s));
    const nlohmann::json status = daemon.status();
    daemon.stop();
    INFO(status.dump());
    CHECK(status["frames"]["processed"] == 0);
    CHECK(status["gravity"]["implausible_frames"].get<std::uint64_t>() >= 5);
  }
  // The right way up, the same scene: gravity used, no flag.
  {
    const std::string shm = unique_shm_name("upright");
    TravdConfig config = test_config(shm);
    Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(MemoryDepthSource::Options{}));
    daemon.start();
    REQUIRE(run_until(daemon, [&] { return frames_processed(daemon) >= 5; }, 120s));
    const nlohmann::json status = daemon.status();
    daemon.stop();
    INFO(status.dump());
    CHECK(status["gravity"]["implausible_frames"] == 0);
    CHECK(status["gravity"]["in_use"]["verdict"] == "plausible");
    CHECK(status["gravity"]["in_use"]["pitch_down_deg"].get<double>() == Approx(20.0).margin(0.01));
  }
}

// Everything the daemon writes to stderr (its log) while in scope, for the
// tests that count log lines.
class CaptureStderr {
 public:
  CaptureStderr() {
    char pattern[] = "/tmp/travd_pipeline_stderr_XXXXXX";
    const int fd = mkstemp(pattern);
    REQUIRE(fd >= 0);
    path_ = pattern;
    std::fflush(stderr);
    saved_ = dup(2);
    dup2(fd, 2);
    close(fd);
  }
  ~CaptureStderr() { restore(); std::remove(path_.c_str()); }
  CaptureStderr(const CaptureStderr&) = delete;
  CaptureStderr& operator=(const CaptureStderr&) = delete;
  std::string text() {
    restore();
    std::FILE* in = std::fopen(path_.c_str(), "r");
    std::string out;
    if (in == nullptr) return out;
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, in)) > 0;) out.append(buffer, n);
    std::fclose(in);
    std::fputs(out.c_str(), stderr);  // still shown with the test's output
    return out;
  }

 private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    dup2(saved_, 2);
    close(saved_);
    saved_ = -1;
  }
  std::string path_;
  int saved_ = -1;
};

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST_CASE("pipeline: a pose no window can be placed at holds the window, flagged, counted, logged once",
          "[daemon][pipeline]") {
  // Under UBSan this once aborted with its report lost to the stderr capture:
  // the absurd frames' drop edges had cell indices of INT_MIN and the
  // neighbour offsets overflowed. Cells beyond the index range are skipped now
  // (grid::kMaxCellIndex; tests/label, tests/grid).
  const std::string shm = unique_shm_name("held");
  TravdConfig config = test_config(shm);
  auto owned = std::make_unique<MemoryDepthSource>(MemoryDepthSource::Options{});
  MemoryDepthSource* source = owned.get();
  CaptureStderr log;
  Daemon daemon(config, travd::to_toml(config), std::move(owned));
  daemon.start();
  ShmReader reader(shm);
  REQUIRE(run_until(daemon, [&] { return reader.header().map_sequence >= 3; }, 120s));
  source->absurd(true);
  travd_shm_header held{};
  REQUIRE(run_until(daemon, [&] {
    held = reader.header();
    return (held.degraded_bits & TRAVD_SHM_DEGRADED_WINDOW_HELD) != 0;
  }, 120s));
  // The window stays where the camera last was placeable (x < 0.1 m), not at 1e300.
  CHECK(std::isfinite(held.robot_x_m));
  CHECK(std::abs(held.robot_x_m) < 1.0);
  CHECK(std::abs(held.origin_x_m) < 10.0);
  const nlohmann::json during = daemon.status();
  CHECK(during["degraded"]["reasons"].dump().find("window_held") != std::string::npos);
  // Maps keep coming while held, and the flag goes once the pose is placeable again.
  REQUIRE(run_until(daemon, [&] { return reader.header().map_sequence >= held.map_sequence + 2; }, 120s));
  CHECK((reader.header().degraded_bits & TRAVD_SHM_DEGRADED_WINDOW_HELD) != 0);
  source->absurd(false);
  travd_shm_header after{};
  REQUIRE(run_until(daemon, [&] {
    after = reader.header();
    return after.map_sequence > held.map_sequence && (after.degraded_bits & TRAVD_SHM_DEGRADED_WINDOW_HELD) == 0;
  }, 120s));
  const nlohmann::json status = daemon.status();
  daemon.stop();
  // Each held map is counted once in publish_errors, and the episode is
  // logged once at each end; the end line says how many maps were held.
  const std::uint64_t errors = status["frames"]["publish_errors"].get<std::uint64_t>();
  CHECK(errors >= 3);
  const std::string text = log.text();
  CHECK(occurrences(text, "cannot place the map window") == 1);
  CHECK(occurrences(text, "map window follows the camera again") == 1);
  CHECK(text.find("after " + std::to_string(errors) + " maps held") != std::string::npos);
}

TEST_CASE("pipeline: frames that keep coming late are not stale input", "[daemon][pipeline]") {
  // A replay behind its schedule stamps frames with their due times, seconds
  // ago; they still arrive, so the map is not flagged input_stale (it was,
  // when staleness was judged by the frames' stamps).
  const std::string shm = unique_shm_name("late");
  TravdConfig config = test_config(shm);
  config.daemon.input_stale_s = 2.0;
  MemoryDepthSource::Options options;
  options.arrival_lag = 10s;
  Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
  daemon.start();
  ShmReader reader(shm);
  REQUIRE(run_until(daemon, [&] { return reader.header().map_sequence >= 20; }, 120s));
  const travd_shm_header header = reader.header();
  CHECK((header.degraded_bits & TRAVD_SHM_DEGRADED_INPUT_STALE) == 0);
  CHECK(daemon.status()["degraded"]["reasons"].dump().find("input_stale") == std::string::npos);
  daemon.stop();
}

TEST_CASE("pipeline: the shm heartbeat advances while no map is published", "[daemon][pipeline]") {
  const std::string shm = unique_shm_name("heartbeat");
  TravdConfig config = test_config(shm);
  config.daemon.input_stale_s = 60.0;  // no stale republishing during the test
  MemoryDepthSource::Options options;
  options.frames_to_serve = 10;
  options.streaming_after_last = true;
  Daemon daemon(config, travd::to_toml(config), std::make_unique<MemoryDepthSource>(options));
  daemon.start();
  REQUIRE(run_until(daemon, [&] {
    const nlohmann::json f = daemon.status()["frames"];
    return f["acquired"] == 10 && f["in_flight"] <= 1;
  }, 120s));
  ShmReader reader(shm);
  const travd_shm_header last_map = reader.header();
  REQUIRE(last_map.map_sequence > 0);
  // Two beats past the last publish, with no new map.
  travd_shm_header beat{};
  REQUIRE(run_until(daemon, [&] {
    beat = reader.header();
    return beat.heartbeat_ns > last_map.publish_time_ns + 2 * TRAVD_SHM_HEARTBEAT_PERIOD_MS * 1000000ULL;
  }, 30s));
  CHECK(beat.map_sequence == last_map.map_sequence);
  CHECK(beat.publish_time_ns == last_map.publish_time_ns);
  CHECK(beat.liveness_max_age_ms == TRAVD_SHM_LIVENESS_MAX_AGE_MS);
  daemon.stop();
}
