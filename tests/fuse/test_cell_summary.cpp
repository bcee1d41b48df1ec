// summarize_cell(): the cell the shm and UDP outputs publish. Cells are built
// by hand, so each expectation follows from the contract alone:
// p_non_traversable_255 = round(255 * P), height_mm = round(1000 * h) within
// +-32767, and the "never observed" values for a missing cell.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fuse/cell_summary.hpp"

using travd::CellState;
using travd::CellSummary;
using travd::MapCell;
using travd::TraversabilityMap;

namespace {

// Log-odds whose probability is `p` (to float precision).
float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

MapCell cell_with(float log_odds, float height_m) {
  MapCell cell;
  cell.log_odds = log_odds;
  cell.height_m = height_m;
  cell.observations = 1;
  cell.height_samples = 1;
  return cell;
}

std::int16_t height_mm_of(float height_m) {
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const MapCell cell = cell_with(0.0f, height_m);
  return travd::summarize_cell(map, &cell).height_mm;
}

std::uint8_t p255_of(double p) {
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const MapCell cell = cell_with(logit(p), 0.0f);
  return travd::summarize_cell(map, &cell).p_non_traversable_255;
}

}  // namespace

TEST_CASE("a cell never observed is published with the prior and no height", "[fuse][cell_summary]") {
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const CellSummary summary = travd::summarize_cell(map, nullptr);
  CHECK(summary.state == CellState::kUnobserved);
  CHECK(summary.p_non_traversable_255 == 128);
  CHECK(summary.height_mm == std::numeric_limits<std::int16_t>::min());
  CHECK(summary == CellSummary{});
}

TEST_CASE("the probability is rounded to the nearest 1/255", "[fuse][cell_summary]") {
  CHECK(p255_of(0.5) == 128);  // 127.5 exactly: halves go up
  CHECK(p255_of(100.45 / 255.0) == 100);
  CHECK(p255_of(100.55 / 255.0) == 101);
  CHECK(p255_of(1.0 / 3.0) == 85);
  CHECK(p255_of(2.0 / 3.0) == 170);
  CHECK(p255_of(0.4 / 255.0) == 0);
  CHECK(p255_of(254.6 / 255.0) == 255);
  // Log-odds beyond any clamp still land in 0..255.
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const MapCell certain = cell_with(std::numeric_limits<float>::infinity(), 0.0f);
  const MapCell impossible = cell_with(-std::numeric_limits<float>::infinity(), 0.0f);
  CHECK(travd::summarize_cell(map, &certain).p_non_traversable_255 == 255);
  CHECK(travd::summarize_cell(map, &impossible).p_non_traversable_255 == 0);
}

TEST_CASE("the height is rounded to whole mm, halves away from zero", "[fuse][cell_summary]") {
  CHECK(height_mm_of(0.0f) == 0);
  CHECK(height_mm_of(0.123f) == 123);
  CHECK(height_mm_of(0.0124f) == 12);
  CHECK(height_mm_of(-0.0124f) == -12);
  CHECK(height_mm_of(0.0126f) == 13);
  CHECK(height_mm_of(-0.0126f) == -13);  // truncation would give -12
  // 0.0125f is 12.5000002 mm: just above the half, either sign.
  CHECK(height_mm_of(0.0125f) == 13);
  CHECK(height_mm_of(-0.0125f) == -13);
  CHECK(height_mm_of(-1.5f) == -1500);
}

TEST_CASE("the height saturates at +-32767 mm and INT16_MIN stays 'no height'", "[fuse][cell_summary]") {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  CHECK(height_mm_of(32.767f) == 32767);
  CHECK(height_mm_of(40.0f) == 32767);
  CHECK(height_mm_of(-40.0f) == -32767);
  CHECK(height_mm_of(-32.7675f) == -32767);  // rounds to -32768, which means "no height"
  CHECK(height_mm_of(kInf) == 32767);
  CHECK(height_mm_of(-kInf) == -32767);
  CHECK(height_mm_of(std::numeric_limits<float>::quiet_NaN()) == std::numeric_limits<std::int16_t>::min());
}

TEST_CASE("the state is the map's classification of the cell", "[fuse][cell_summary]") {
  // Default FuseConfig: unknown within 0.1 of P = 0.5.
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const MapCell undecided = cell_with(logit(0.55), 0.0f);
  const MapCell blocked = cell_with(logit(0.7), 0.0f);
  const MapCell free_cell = cell_with(logit(0.3), 0.0f);
  CHECK(travd::summarize_cell(map, &undecided).state == CellState::kUnknown);
  CHECK(travd::summarize_cell(map, &blocked).state == CellState::kNonTraversable);
  CHECK(travd::summarize_cell(map, &free_cell).state == CellState::kTraversable);
}

TEST_CASE("CellSummarizer equals summarize_cell over runs of equal and changing cells", "[fuse][cell_summary]") {
  const TraversabilityMap map(travd::FuseConfig{}, 0.04);
  const std::vector<MapCell> cells{cell_with(logit(0.97), 0.1f), cell_with(logit(0.97), -0.2f),
                                   cell_with(logit(0.12), 0.3f), cell_with(0.0f, 0.0f),
                                   cell_with(logit(0.97), 0.5f), cell_with(logit(0.12), 0.6f)};
  const std::vector<std::uint8_t> expected_p255{247, 247, 31, 128, 247, 31};  // round(255 * P)
  travd::CellSummarizer summarize;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    CAPTURE(i);
    const CellSummary summary = summarize(map, &cells[i]);
    CHECK(summary == travd::summarize_cell(map, &cells[i]));
    CHECK(summary.p_non_traversable_255 == expected_p255[i]);
    CHECK(summarize(map, nullptr) == CellSummary{});  // interleaved gaps do not disturb the memo
  }
}

TEST_CASE("summarize_window equals summarize_cell of every cell, across tiles and gaps", "[fuse][cell_summary]") {
  // Observed cells scattered over tiles on both sides of index 0, so windows
  // start and end inside tiles, cross tile edges, and hold cells of touched
  // tiles never observed as well as tiles never touched.
  TraversabilityMap map(travd::FuseConfig{}, 0.04);
  std::mt19937 random(7);
  std::uniform_int_distribution<std::int32_t> index(-150, 150);
  std::uniform_real_distribution<double> range_m(0.5, 4.0);
  std::uniform_real_distribution<float> height_m(-0.3f, 0.3f);
  for (int i = 0; i < 3000; ++i) {
    const auto label = (i % 3 == 0) ? travd::Traversability::kNonTraversable : travd::Traversability::kTraversable;
    map.update(index(random) / 2, index(random), label, range_m(random), height_m(random));
  }
  struct Window {
    std::int32_t min_ix, min_iy;
    int width, height;
  };
  for (const Window w : {Window{-100, -90, 150, 7}, Window{-64, 0, 64, 3}, Window{5, -200, 200, 130},
                         Window{1000, 1000, 17, 2}, Window{-1, -1, 1, 1}}) {
    CAPTURE(w.min_ix, w.min_iy, w.width, w.height);
    std::vector<CellSummary> out(static_cast<std::size_t>(w.width * w.height));
    travd::summarize_window(map, w.min_ix, w.min_iy, w.width, out);
    int observed = 0, differ = 0;
    for (int row = 0; row < w.height; ++row) {
      for (int column = 0; column < w.width; ++column) {
        const MapCell* cell = map.find(w.min_ix + column, w.min_iy + row);
        observed += cell != nullptr ? 1 : 0;
        differ += out[static_cast<std::size_t>(row * w.width + column)] == travd::summarize_cell(map, cell) ? 0 : 1;
      }
    }
    CHECK(differ == 0);
    if (w.min_ix < 100 && w.width * w.height >= 64) CHECK(observed > 0);  // the large ones over the updated area

    // The walk itself (also what the status snapshot reads states through):
    // every index once, in order, each with the cell find() gives.
    std::size_t next = 0;
    int wrong_cell = 0;
    travd::for_each_window_cell(map, w.min_ix, w.min_iy, w.width, w.height,
                                [&](std::size_t k, const MapCell* cell) {
                                  const auto row = static_cast<int>(k) / w.width, column = static_cast<int>(k) % w.width;
                                  wrong_cell += (k == next++ && cell == map.find(w.min_ix + column, w.min_iy + row)) ? 0 : 1;
                                });
    CHECK(next == out.size());
    CHECK(wrong_cell == 0);
  }
}
