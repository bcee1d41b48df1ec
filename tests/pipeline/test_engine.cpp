#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "pipeline/engine.hpp"
#include "synthetic_scene.hpp"

// Counts heap allocations in this test binary: the per-frame path must not
// allocate once the engine is warm (the daemon's real-time stages rely on it).
namespace {
std::atomic<std::size_t> g_allocations{0};
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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
  const std::size_t before = g_allocations.load();
  for (int i = 0; i < 5; ++i) engine.process(frame.depth, frame.camera_to_map);
  CHECK(g_allocations.load() - before == 0);
}
