#include <catch2/catch.hpp>

#include "pipeline/engine.hpp"
#include "support/counting_allocator.hpp"
#include "synthetic_scene.hpp"

// The per-frame path must not allocate once the engine is warm: the daemon's
// real-time stages rely on it.
using travd::CellState;

TEST_CASE("the engine labels a floor with a 15 cm box: floor safe, box edges not", "[pipeline]") {
  const auto frame = travd::bench::make_synthetic_frame(320, 240);
  travd::Engine engine(travd::EngineConfig{}, frame.intrinsics);
  const auto stats = engine.process(frame.depth, frame.camera_to_map);
  CHECK(stats.valid_points > 30000);
  CHECK(stats.valid_normals > stats.valid_points / 2);
  const auto& map = engine.map();
  // The box spans x 1.5..2.0, y -0.6..-0.1 (cells ix 37..49, iy -15..-3).
  int floor_ok = 0, floor_total = 0;
  for (int ix = 25; ix < 35; ++ix)
    for (int iy = 5; iy < 10; ++iy) {
      const auto s = map.state(ix, iy);
      if (s == CellState::kUnobserved) continue;
      ++floor_total;
      floor_ok += s == CellState::kTraversable;
    }
  CHECK(floor_total > 20);
  CHECK(floor_ok == floor_total);
  // The box's front face at x = 1.5 and the floor just before it.
  CHECK(map.state(37, -8) == CellState::kNonTraversable);
  CHECK(map.state(36, -8) == CellState::kNonTraversable);
}

TEST_CASE("the engine does not allocate per frame once warm", "[pipeline][alloc]") {
  const auto frame = travd::bench::make_synthetic_frame(640, 480);
  travd::Engine engine(travd::EngineConfig{}, frame.intrinsics);
  for (int i = 0; i < 3; ++i) engine.process(frame.depth, frame.camera_to_map);
  const long before = travd::test::allocation_count();
  for (int i = 0; i < 5; ++i) engine.process(frame.depth, frame.camera_to_map);
  CHECK(travd::test::allocation_count() - before == 0);
  // The counter itself works: a fresh engine allocates.
  { travd::Engine another(travd::EngineConfig{}, frame.intrinsics); }
  CHECK(travd::test::allocation_count() > before);
}

namespace {
// Records the steps in the order the engine reports them (travd bench times them so).
class StepLog final : public travd::FrameStepObserver {
 public:
  void step_done(travd::FrameStep step) override { steps.push_back(step); }
  std::vector<travd::FrameStep> steps;
};
}  // namespace

TEST_CASE("label_and_fuse reports grid, rules, labels, fusion once each, in order, and changes nothing",
          "[pipeline]") {
  using travd::FrameStep;
  const auto frame = travd::bench::make_synthetic_frame(320, 240);
  travd::Engine observed(travd::EngineConfig{}, frame.intrinsics);
  travd::Engine plain(travd::EngineConfig{}, frame.intrinsics);
  StepLog log;
  (void)observed.compute_normals(frame.depth);
  const travd::FrameStats with = observed.label_and_fuse(frame.camera_to_map, &log);
  const travd::FrameStats without = plain.process(frame.depth, frame.camera_to_map);
  CHECK(log.steps == std::vector<FrameStep>{FrameStep::kGrid, FrameStep::kRules, FrameStep::kLabel, FrameStep::kFuse});
  CHECK(with.valid_points == without.valid_points);
  CHECK(with.columns == without.columns);
  CHECK(with.non_traversable_columns == without.non_traversable_columns);
  CHECK(observed.map().observed_cells() == plain.map().observed_cells());
}
