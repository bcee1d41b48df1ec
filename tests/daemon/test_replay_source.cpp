// The daemon's replay source on small recorded sequences: a bad frame in a
// looping replay is logged once and counted on every pass; frames delivered
// behind the recording's schedule are counted as late.
#include <catch2/catch.hpp>

#include <filesystem>
#include <thread>
#include <vector>

#include "config/config.hpp"
#include "daemon/depth_source.hpp"
#include "daemon/frame_pool.hpp"
#include "io/png.hpp"
#include "io/test_files.hpp"

using travd::daemon::NextResult;
using travd::daemon::ReplayDepthSource;
using namespace std::chrono_literals;

namespace {

// Frames a, b, c at 30 Hz; b's image is missing.
struct LoopingSequence {
  travd::test::TempDir tmp;
  LoopingSequence() {
    std::filesystem::create_directories(tmp.path() / "depth");
    const std::vector<std::uint16_t> pixels(4 * 3, 5000);
    for (const char* name : {"depth/a.png", "depth/c.png"}) travd::write_png_gray16(tmp.file(name), 4, 3, pixels.data());
    tmp.write("depth.txt", "0.0000 depth/a.png\n0.0333 depth/b.png\n0.0667 depth/c.png\n");
  }
  [[nodiscard]] travd::TravdConfig config(travd::ReplayPacing pacing) const {
    travd::TravdConfig c;
    c.replay.sequence_dir = tmp.path().string();
    c.replay.pacing = pacing;
    c.replay.loop = true;
    return c;
  }
};

}  // namespace

TEST_CASE("replay source: a looping replay reports a bad frame once and counts it every pass", "[daemon][replay]") {
  const LoopingSequence sequence;
  ReplayDepthSource source(sequence.config(travd::ReplayPacing::kFast));
  source.start();
  travd::daemon::FrameSlot slot;
  slot.depth.resize(4, 3);
  std::vector<NextResult> results;
  for (int i = 0; i < 9; ++i) results.push_back(source.next(slot, 100ms));  // three passes
  const std::vector<NextResult> expected{NextResult::kFrame,          NextResult::kBadFrame,
                                         NextResult::kFrame,          NextResult::kFrame,
                                         NextResult::kBadFrameAgain,  NextResult::kFrame,
                                         NextResult::kFrame,          NextResult::kBadFrameAgain,
                                         NextResult::kFrame};
  CHECK(results == expected);
  const auto status = source.status();
  CHECK(status["bad_frames"] == 3);
  CHECK(status["passes_completed"] == 2);
  CHECK(status["frames_read"] == 6);
}

TEST_CASE("replay source: frames behind the recording's schedule are counted late", "[daemon][replay]") {
  const LoopingSequence sequence;
  ReplayDepthSource source(sequence.config(travd::ReplayPacing::kRealtime));
  source.start();
  // Two frame periods and more pass before the first frame is asked for:
  // it is due at start, so it arrives behind by at least that.
  std::this_thread::sleep_for(100ms);
  travd::daemon::FrameSlot slot;
  slot.depth.resize(4, 3);
  REQUIRE(source.next(slot, 100ms) == NextResult::kFrame);
  const auto status = source.status();
  CHECK(status["late_frames"] == 1);
  CHECK(status["behind_schedule_s"].get<double>() >= 0.1);
}
