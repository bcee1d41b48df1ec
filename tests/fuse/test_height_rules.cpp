// The height rules of the fused map (fuse/traversability_map.hpp): the step
// rule on fused heights, a table top ringed by non-traversable cells, the
// border rule's undecided columns decided by the fused neighbourhood.
//
// Each frame here is a FrameLabels as the labeller would give it: every
// column traversable (a frame holding one side of a step only finds no step).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <deque>
#include <functional>
#include <set>
#include <vector>

#include "fuse/traversability_map.hpp"

using travd::CellState;
using travd::ColumnLabel;
using travd::FrameLabels;
using travd::FuseConfig;
using travd::TraversabilityMap;

namespace {

constexpr double kCellM = 0.04;  // step radius 0.10 m = 2.5 cells, max step 0.10 m

using HeightAt = std::function<float(int ix, int iy)>;  // NaN: not in this frame

FrameLabels frame(int x0, int x1, int y0, int y1, const HeightAt& height, std::uint8_t reasons = 0) {
  FrameLabels labels;
  for (int iy = y0; iy < y1; ++iy) {
    for (int ix = x0; ix < x1; ++ix) {
      const float h = height(ix, iy);
      if (std::isnan(h)) continue;
      ColumnLabel c;
      c.ix = ix;
      c.iy = iy;
      c.kept_cells = 1;
      c.height_m = h;
      c.range_m = 1.5f;
      c.reasons = reasons;
      c.conclusive = (reasons & travd::kReasonIncomplete) == 0;
      labels.columns.push_back(c);
    }
  }
  return labels;
}

TraversabilityMap map_with(bool height_rules) {
  FuseConfig config;
  config.height_rules = height_rules;
  TraversabilityMap map(config, kCellM);
  map.reserve_frame(100 * 100);
  return map;
}

// Every cell reachable from (ix, iy) over traversable cells, 8-connected.
std::set<std::array<int, 2>> reachable(const TraversabilityMap& map, int ix, int iy) {
  std::set<std::array<int, 2>> seen;
  std::deque<std::array<int, 2>> queue{{ix, iy}};
  while (!queue.empty()) {
    const auto [x, y] = queue.front();
    queue.pop_front();
    if (seen.count({x, y}) != 0 || map.state(x, y) != CellState::kTraversable) continue;
    seen.insert({x, y});
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) queue.push_back({x + dx, y + dy});
    }
  }
  return seen;
}

}  // namespace

TEST_CASE("a step whose two sides are only seen in different frames is caught", "[fuse]") {
  // Low floor for x < 10, a 15 cm platform from x = 10; no frame holds both.
  const HeightAt low = [](int ix, int) { return ix < 10 ? 0.0f : NAN; };
  const HeightAt high = [](int ix, int) { return ix >= 10 ? 0.15f : NAN; };
  for (const bool rules : {false, true}) {
    TraversabilityMap map = map_with(rules);
    for (int k = 0; k < 5; ++k) {
      map.integrate(frame(0, 20, 0, 10, low));
      map.integrate(frame(0, 20, 0, 10, high));
    }
    INFO("height_rules " << rules);
    for (int ix = 0; ix < 20; ++ix) {
      // Within step_radius_m (2.5 cells) of the other side: x = 8..11.
      const bool at_step = ix >= 8 && ix <= 11;
      INFO("ix " << ix);
      CHECK(map.state(ix, 5) == (rules && at_step ? CellState::kNonTraversable : CellState::kTraversable));
      // The per-frame evidence alone calls every cell safe: what was missed before.
      CHECK(TraversabilityMap::probability(map.find(ix, 5)->log_odds) < 0.5);
    }
    if (rules) {
      // Published consistently: the probability agrees with the state.
      CHECK(TraversabilityMap::probability(map.published_log_odds(*map.find(9, 5))) >= 0.97 - 1e-6);
    }
  }
}

TEST_CASE("a step of exactly max_step_m is not one, just above it is", "[fuse]") {
  for (const float rise : {0.0995f, 0.1005f}) {
    TraversabilityMap map = map_with(true);
    map.integrate(frame(0, 20, 0, 10, [](int ix, int) { return ix < 10 ? 0.0f : NAN; }));
    map.integrate(frame(0, 20, 0, 10, [rise](int ix, int) { return ix >= 10 ? rise : NAN; }));
    CHECK(map.state(9, 5) == (rise > 0.1f ? CellState::kNonTraversable : CellState::kTraversable));
  }
}

TEST_CASE("a table top above max_step_m is ringed: no traversable path from the floor onto it", "[fuse]") {
  // Floor 60 x 60 cells; a table top at 0.8 m over x 20..39, y 20..31. The
  // floor frames never see the top (a camera below it sees the floor up to
  // its edge), the top frames only the top (a camera above it).
  auto on_top = [](int ix, int iy) { return ix >= 20 && ix < 40 && iy >= 20 && iy < 32; };
  const HeightAt floor = [&](int ix, int iy) { return on_top(ix, iy) ? NAN : 0.0f; };
  const HeightAt top = [&](int ix, int iy) { return on_top(ix, iy) ? 0.8f : NAN; };
  TraversabilityMap map = map_with(true);
  for (int k = 0; k < 4; ++k) {
    map.integrate(frame(0, 60, 0, 60, floor));
    map.integrate(frame(0, 60, 0, 60, top));
  }
  // Both are flat: the far floor and the middle of the top stay traversable.
  CHECK(map.state(2, 2) == CellState::kTraversable);
  CHECK(map.state(30, 26) == CellState::kTraversable);
  // The ring: every observed cell within 2 cells of the top's edge, both sides.
  int ring = 0;
  for (int iy = 16; iy < 36; ++iy) {
    for (int ix = 16; ix < 44; ++ix) {
      const int dx = ix < 20 ? 20 - ix : (ix >= 40 ? ix - 39 : 0);
      const int dy = iy < 20 ? 20 - iy : (iy >= 32 ? iy - 31 : 0);
      const int inside_x = on_top(ix, iy) ? std::min(ix - 20, 39 - ix) : 99;
      const int inside_y = on_top(ix, iy) ? std::min(iy - 20, 31 - iy) : 99;
      const bool near_edge = on_top(ix, iy) ? std::min(inside_x, inside_y) < 2
                                            : dx * dx + dy * dy <= 6;  // within 2.5 cells of a top cell
      if (!near_edge) continue;
      INFO("cell " << ix << ", " << iy);
      CHECK(map.state(ix, iy) == CellState::kNonTraversable);
      ++ring;
    }
  }
  CHECK(ring > 150);
  // And no path: nothing reachable from the floor lies on the top.
  for (const auto& cell : reachable(map, 2, 2)) {
    INFO("reached " << cell[0] << ", " << cell[1]);
    REQUIRE_FALSE(on_top(cell[0], cell[1]));
  }
}

TEST_CASE("without the height rules the same table top joins the floor", "[fuse]") {
  auto on_top = [](int ix, int iy) { return ix >= 20 && ix < 40 && iy >= 20 && iy < 32; };
  TraversabilityMap map = map_with(false);
  map.integrate(frame(0, 60, 0, 60, [&](int ix, int iy) { return on_top(ix, iy) ? NAN : 0.0f; }));
  map.integrate(frame(0, 60, 0, 60, [&](int ix, int iy) { return on_top(ix, iy) ? 0.8f : NAN; }));
  bool reached_top = false;
  for (const auto& cell : reachable(map, 2, 2)) reached_top |= on_top(cell[0], cell[1]);
  CHECK(reached_top);
}

TEST_CASE("the border rule's undecided columns are decided by a complete, flat fused neighbourhood", "[fuse]") {
  const HeightAt flat = [](int, int) { return 0.0f; };
  TraversabilityMap map = map_with(true);
  // Complete views of a flat floor over x, y in 0..19.
  map.integrate(frame(0, 20, 0, 20, flat));
  // A frame that saw the same floor only near its border: every column
  // inconclusive, one of them (x = 19) truncated itself.
  FrameLabels rim = frame(10, 20, 0, 20, flat, travd::kReasonIncomplete);
  for (ColumnLabel& c : rim.columns) {
    if (c.ix == 19) c.reasons |= travd::kReasonTruncated;
  }
  const float before = map.find(12, 10)->log_odds;
  const float edge_before = map.find(18, 10)->log_odds;
  map.integrate(rim);
  // Decided: its whole disc has fused heights and no step.
  CHECK(map.find(12, 10)->log_odds < before);
  // Not decided: within the step radius of x = 20, which has no height.
  CHECK(map.find(18, 10)->log_odds == edge_before);
  // A truncated column's height is not fused (its top may lie beyond the image).
  FrameLabels cut = frame(25, 26, 10, 11, [](int, int) { return 0.05f; }, travd::kReasonIncomplete | travd::kReasonTruncated);
  map.integrate(cut);
  CHECK(map.find(25, 10)->height_samples == 0);
  CHECK(map.state(25, 10) == CellState::kUnknown);
}

TEST_CASE("a floor cell beside a wall only ever seen cut off stays undecided", "[fuse]") {
  // The wall's columns (x = 10) are truncated in every frame that sees them,
  // showing only their foot, 5 cm; the floor beside them is inconclusive.
  TraversabilityMap map = map_with(true);
  map.integrate(frame(0, 10, 0, 10, [](int, int) { return 0.0f; }));
  for (int k = 0; k < 5; ++k) {
    FrameLabels labels = frame(5, 11, 0, 10, [](int ix, int) { return ix == 10 ? 0.05f : 0.0f; },
                               travd::kReasonIncomplete);
    for (ColumnLabel& c : labels.columns) {
      if (c.ix == 10) c.reasons |= travd::kReasonTruncated;
    }
    map.integrate(labels);
  }
  CHECK(map.state(9, 5) == CellState::kTraversable);  // first frame: complete, conclusive
  CHECK(map.state(10, 5) == CellState::kUnknown);
  // x = 8, 9 were traversable from the first frame; none of the rim frames
  // added evidence to the cells beside the wall.
  const float settled = map.find(9, 5)->log_odds;
  map.integrate(frame(5, 11, 0, 10, [](int, int) { return 0.0f; }, travd::kReasonIncomplete));
  CHECK(map.find(9, 5)->log_odds == settled);
}

TEST_CASE("a flag from one wrong height clears when the heights settle", "[fuse]") {
  TraversabilityMap map = map_with(true);
  const HeightAt flat = [](int, int) { return 0.0f; };
  map.integrate(frame(0, 10, 0, 10, flat));
  // The first sample of a new cell, x = 10, is 30 cm off (a flying pixel).
  map.integrate(frame(10, 11, 0, 10, [](int, int) { return 0.3f; }));
  CHECK(map.state(9, 5) == CellState::kNonTraversable);
  for (int k = 0; k < 60; ++k) map.integrate(frame(0, 11, 0, 10, flat));
  CHECK(map.state(9, 5) == CellState::kTraversable);
  CHECK(map.state(10, 5) == CellState::kTraversable);
}
