// One per-frame method: `travd run` on a replay paced "fast" processes every
// frame, in order, through its four stage threads, and the map it publishes
// on shm equals cell for cell (state, probability, height) the same window
// cut from the map that `travd replay`'s loop (app/sequence_replay.hpp) builds
// from the same sequence and config on one thread.
#include <catch2/catch.hpp>

#include <string>

#include "acquire/tum_sequence.hpp"
#include "app/sequence_replay.hpp"
#include "config/config.hpp"
#include "daemon/daemon_harness.hpp"
#include "daemon/daemon_setup.hpp"
#include "fuse/cell_summary.hpp"

using namespace travd::daemon_test;
using namespace std::chrono_literals;

TEST_CASE("travd run on a fast replay publishes exactly travd replay's map", "[daemon][equivalence]") {
  const std::string test = "equivalence";
  ScratchDir scratch;
  const std::string sequence_dir = scratch.file("seq");
  // A turning drive past steps and ramps: many cells seen from several frames.
  run_sim(scratch, sequence_dir,
          {"--scene", "lab", "--width", "320", "--height", "240", "--frames", "90", "--turn-deg-s", "8", "--seed",
           "5"});

  ShmNameGuard shm(unique_shm_name());
  DaemonTestConfig config;
  config.sequence_dir = sequence_dir;
  config.pacing = "fast";
  config.shm_name = shm.name();
  config.window_cells = 300;  // 12 m: the whole drive
  config.status_socket = scratch.file("status.sock");
  const FinishedRun run = run_until_input_ends(scratch, config, test, 60s);
  const travd::TravdConfig travd_config = travd::load_config(run.config_path);
  const travd::TumSequence sequence = travd::TumSequence::open(sequence_dir, travd_config.replay.max_time_difference_s);
  const auto& frames = run.status["frames"];
  report_figure(test, "daemon frames " + frames.dump());
  CHECK(frames["processed"] == sequence.size());
  CHECK(frames["dropped"] == 0);
  CHECK(frames["queue_policy"] == "every_frame");

  // The replay's map of the same sequence and config, on this thread.
  travd::Engine engine(travd::engine_config(travd_config), sequence.intrinsics());
  const auto replayed = travd::app::replay_sequence(sequence, travd_config, engine, sequence.size());
  REQUIRE(replayed.processed == sequence.size());

  const travd_shm_header* header = header_of(run.seen.latest_copy);
  REQUIRE(header != nullptr);
  std::size_t observed = 0, differing = 0;
  for (std::uint32_t row = 0; row < header->height_cells; ++row) {
    for (std::uint32_t column = 0; column < header->width_cells; ++column) {
      const travd_shm_cell published = travd_shm_cell_at(header, column, row);
      const travd::MapCell* cell = engine.map().find(header->origin_ix + static_cast<std::int32_t>(column),
                                                     header->origin_iy + static_cast<std::int32_t>(row));
      const travd::CellSummary expected = travd::summarize_cell(engine.map(), cell);
      observed += cell != nullptr ? 1u : 0u;
      const bool same = published.state == static_cast<std::uint8_t>(expected.state) &&
                        published.p_non_traversable == expected.p_non_traversable_255 &&
                        published.height_mm == expected.height_mm;
      if (!same && differing++ < 5) {
        UNSCOPED_INFO("cell (" << column << ", " << row << "): published state " << int(published.state) << " p "
                               << int(published.p_non_traversable) << " h " << published.height_mm
                               << ", replay state " << int(expected.state) << " p "
                               << int(expected.p_non_traversable_255) << " h " << expected.height_mm);
      }
    }
  }
  report_figure(test, std::to_string(observed) + " observed cells in the window compared, " +
                          std::to_string(differing) + " differ");
  CHECK(observed > 2000);
  CHECK(differing == 0);
  // The window holds the whole map: nothing the replay saw lies outside it.
  CHECK(observed == engine.map().observed_cells());
}
