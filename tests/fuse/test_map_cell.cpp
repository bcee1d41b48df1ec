// The robust running height of a map cell (fuse/map_cell.hpp).
#include <catch2/catch.hpp>

#include "fuse/map_cell.hpp"

using travd::MapCell;
using travd::add_height_sample;

TEST_CASE("the first height sample is taken as it is", "[fuse]") {
  MapCell cell;
  add_height_sample(cell, 0.437f);
  CHECK(cell.height_m == 0.437f);
  CHECK(cell.spread_mm == 0);
  CHECK(cell.height_samples == 1);
}

TEST_CASE("one outlier moves the fused height by at most its clipped share", "[fuse]") {
  MapCell cell;
  for (int i = 0; i < 10; ++i) add_height_sample(cell, i % 2 ? 0.105f : 0.095f);  // +-5 mm noise
  const float before = cell.height_m;
  CHECK(before == Approx(0.1f).margin(0.003));
  CHECK(cell.spread_mm >= 3);
  CHECK(cell.spread_mm <= 6);
  add_height_sample(cell, 0.8f);  // one frame that saw a table top instead
  const float clip = std::max(3.0f * static_cast<float>(cell.spread_mm) * 1e-3f, travd::kHeightClipFloorM);
  // A last-value height would now read 0.8, a mean 0.16.
  CHECK(cell.height_m - before <= clip / 11.0f + 1e-6f);
  CHECK(cell.height_m < 0.105f);
}

TEST_CASE("the fused height follows a changed world within a few windows", "[fuse]") {
  MapCell cell;
  for (int i = 0; i < 40; ++i) add_height_sample(cell, 0.0f);
  int frames = 0;
  while (cell.height_m < 0.35f && frames < 200) {
    add_height_sample(cell, 0.4f);
    ++frames;
  }
  CHECK(frames > 5);     // bounded influence: not at once
  CHECK(frames < 120);   // but the spread opens the clip and the estimate follows
  CHECK(cell.height_samples == 40 + frames);
}
