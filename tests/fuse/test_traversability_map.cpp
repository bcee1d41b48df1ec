#include <catch2/catch.hpp>

#include <cmath>

#include "fuse/traversability_map.hpp"

using travd::CellState;
using travd::FuseConfig;
using travd::TraversabilityMap;
using travd::Traversability;

namespace {
constexpr auto kBad = Traversability::kNonTraversable;
constexpr auto kGood = Traversability::kTraversable;
}  // namespace

TEST_CASE("inverse sensor model is Eq. 13", "[fuse]") {
  CHECK(travd::inverse_sensor_model(kBad, 1.0) == Approx(0.5 + 1.0 / 3.0));
  CHECK(travd::inverse_sensor_model(kGood, 1.0) == Approx(0.5 - 1.0 / 3.0));
  CHECK(travd::inverse_sensor_model(kBad, 4.0) == Approx(0.5 + 1.0 / 18.0));
  CHECK(travd::inverse_sensor_model(kGood, 0.7) == Approx(0.5 - 1.0 / 2.49));
}

TEST_CASE("two updates equal the recursive Bayes formula of Eq. 12", "[fuse]") {
  TraversabilityMap map(FuseConfig{}, 0.04);
  const double p1 = travd::inverse_sensor_model(kBad, 2.0);
  const double p2 = travd::inverse_sensor_model(kBad, 1.5);
  map.update(3, -4, kBad, 2.0, 0.0f);
  map.update(3, -4, kBad, 1.5, 0.0f);
  // Eq. 12 with prior 0.5: P = [1 + (1-p2)/p2 * (1-p1)/p1 * 1]^-1
  const double expected = 1.0 / (1.0 + (1.0 - p2) / p2 * (1.0 - p1) / p1);
  const auto* cell = map.find(3, -4);
  REQUIRE(cell != nullptr);
  CHECK(TraversabilityMap::probability(cell->log_odds) == Approx(expected).epsilon(1e-6));
  CHECK(cell->observations == 2);
  CHECK(map.state(3, -4) == CellState::kNonTraversable);
}

TEST_CASE("clamping bounds the belief so the map can change with the world", "[fuse]") {
  FuseConfig config;  // clamp to [0.12, 0.97]
  TraversabilityMap map(config, 0.04);
  for (int i = 0; i < 100; ++i) map.update(0, 0, kBad, 1.0, 0.0f);
  CHECK(TraversabilityMap::probability(map.find(0, 0)->log_odds) == Approx(config.max_probability).epsilon(1e-5));
  // From the clamp, count the traversable observations at 1 m needed to flip:
  // logit(0.97) = 3.476, each observation adds logit(1/6) = -1.609, the cell
  // leaves the unknown band (|logit| <= logit(0.6) = 0.405) after 3 (3.476 - 3*1.609 = -1.35).
  map.update(0, 0, kGood, 1.0, 0.0f);
  CHECK(map.state(0, 0) == CellState::kNonTraversable);
  map.update(0, 0, kGood, 1.0, 0.0f);
  CHECK(map.state(0, 0) == CellState::kUnknown);
  map.update(0, 0, kGood, 1.0, 0.0f);
  CHECK(map.state(0, 0) == CellState::kTraversable);
  for (int i = 0; i < 100; ++i) map.update(0, 0, kGood, 1.0, 0.0f);
  CHECK(TraversabilityMap::probability(map.find(0, 0)->log_odds) == Approx(config.min_probability).epsilon(1e-5));
}

TEST_CASE("a single far observation stays unknown, a near one does not", "[fuse]") {
  TraversabilityMap map(FuseConfig{}, 0.04);  // unknown band 0.1
  map.update(1, 1, kGood, 4.0, 0.0f);        // P = 0.444
  CHECK(map.state(1, 1) == CellState::kUnknown);
  map.update(2, 2, kGood, 1.0, 0.0f);        // P = 0.167
  CHECK(map.state(2, 2) == CellState::kTraversable);
  CHECK(map.state(9, 9) == CellState::kUnobserved);
}

TEST_CASE("ranges below min_range_m use min_range_m", "[fuse]") {
  TraversabilityMap map(FuseConfig{}, 0.04);
  map.update(0, 0, kBad, 0.0, 0.0f);
  const double expected = travd::inverse_sensor_model(kBad, FuseConfig{}.min_range_m);
  CHECK(TraversabilityMap::probability(map.find(0, 0)->log_odds) == Approx(expected).epsilon(1e-6));
}

TEST_CASE("tiles cover negative indices, bounds and counts track observed cells", "[fuse]") {
  TraversabilityMap map(FuseConfig{}, 0.04);
  map.reserve_tiles(4);
  CHECK(map.bounds().empty());
  map.update(-1, -1, kGood, 1.0, 0.1f);
  map.update(-65, 64, kBad, 1.0, 0.2f);
  map.update(200, -300, kGood, 1.0, 0.3f);
  map.update(200, -300, kGood, 1.0, 0.4f);
  CHECK(map.observed_cells() == 3);
  CHECK(map.bounds().min_ix == -65);
  CHECK(map.bounds().max_ix == 200);
  CHECK(map.bounds().min_iy == -300);
  CHECK(map.bounds().max_iy == 64);
  CHECK(map.find(-1, -1)->height_m == Approx(0.1f));
  // The fused height: the second sample's residual (0.1 m) is clipped to
  // kHeightClipFloorM and weighted 1/2 (fuse/map_cell.hpp).
  CHECK(map.find(200, -300)->height_m == Approx(0.3f + 0.5f * travd::kHeightClipFloorM));
  CHECK(map.find(-1, -2) == nullptr);
  CHECK(map.find(-64, 64) == nullptr);
  // Many tiles: the table grows and every cell is still found.
  for (int t = 0; t < 300; ++t) map.update(t * 64, -t * 64, kBad, 1.0, 0.0f);
  for (int t = 0; t < 300; ++t) CHECK(map.find(t * 64, -t * 64) != nullptr);
  CHECK(map.find(-65, 64) != nullptr);
}

TEST_CASE("integrate skips columns with nothing kept", "[fuse]") {
  TraversabilityMap map(FuseConfig{}, 0.04);
  travd::FrameLabels labels;
  travd::ColumnLabel a;
  a.ix = 1;
  a.iy = 2;
  a.kept_cells = 1;
  a.range_m = 1.0f;
  a.label = kBad;
  travd::ColumnLabel empty = a;
  empty.ix = 5;
  empty.kept_cells = 0;
  labels.columns = {a, empty};
  map.integrate(labels);
  CHECK(map.state(1, 2) == CellState::kNonTraversable);
  CHECK(map.state(5, 2) == CellState::kUnobserved);
}

TEST_CASE("bad fuse configs are refused", "[fuse]") {
  FuseConfig bad;
  bad.min_probability = 0.6;
  CHECK_THROWS_AS(TraversabilityMap(bad, 0.04), std::invalid_argument);
  FuseConfig band;
  band.unknown_band = 0.5;
  CHECK_THROWS_AS(TraversabilityMap(band, 0.04), std::invalid_argument);
}
