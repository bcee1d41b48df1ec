#include <catch2/catch.hpp>
#include <stdexcept>

#include "io/map_score.hpp"

using Catch::Matchers::Contains;
using travd::MapRaster;
using travd::MapScore;

namespace {

constexpr auto kFree = travd::kMapTraversable;
constexpr auto kOcc = travd::kMapNonTraversable;
constexpr auto kUnk = travd::kMapUnknown;

MapRaster raster(int width, int height, double resolution, double origin_x, double origin_y,
                 std::vector<std::uint8_t> cells) {
  MapRaster r;
  r.width_px = width;
  r.height_px = height;
  r.resolution_m = resolution;
  r.origin_x_m = origin_x;
  r.origin_y_m = origin_y;
  r.cells = std::move(cells);
  return r;
}

}  // namespace

TEST_CASE("score_map on aligned rasters counts every kind of cell", "[io][map_score]") {
  // Row 0 is the top row.
  const MapRaster truth = raster(4, 2, 0.04, 0.0, 0.0,
                                 {kFree, kFree, kOcc, kOcc,  //
                                  kFree, kUnk, kOcc, kFree});
  const MapRaster estimate = raster(4, 2, 0.04, 0.0, 0.0,
                                    {kFree, kOcc, kFree, kUnk,  //
                                     kOcc, kOcc, kOcc, kFree});
  const MapScore s = travd::score_map(estimate, truth);
  // Truth's unknown cell is not evaluated: 7 cells.
  CHECK(s.cells_evaluated == 7);
  // (1,0) free->occ, (2,0) occ->free, (0,1) free->occ.
  CHECK(s.wrong == 3);
  CHECK(s.false_traversable == 1);
  CHECK(s.false_non_traversable == 2);
  CHECK(s.unknown == 1);  // (3,0)
  CHECK(s.wrong_pct() == Approx(100.0 * 3 / 7));
  CHECK(s.unknown_pct() == Approx(100.0 / 7));
  CHECK(s.false_traversable_pct() == Approx(100.0 / 7));
  CHECK(s.false_non_traversable_pct() == Approx(200.0 / 7));
  // Obstacles in truth: (2,0), (3,0), (2,1); one of them called traversable.
  CHECK(s.truth_non_traversable == 3);
  CHECK(s.false_traversable_of_obstacles_pct() == Approx(100.0 / 3));
}

TEST_CASE("score_map looks estimate cells up by world position", "[io][map_score]") {
  // Truth: origin (0, 0), 3x2, 1 m cells. Top row spans y in [1, 2).
  const MapRaster truth = raster(3, 2, 1.0, 0.0, 0.0,
                                 {kFree, kOcc, kUnk,  //
                                  kOcc, kFree, kFree});
  // Estimate: origin (1, -1), 3x3: columns span x [1,2) [2,3) [3,4); rows
  // (top first) y [1,2) [0,1) [-1,0).
  const MapRaster estimate = raster(3, 3, 1.0, 1.0, -1.0,
                                    {kFree, kUnk, kOcc,   //
                                     kOcc, kFree, kUnk,   //
                                     kFree, kOcc, kFree});
  // Truth cell x=0 (column 0) is outside the estimate: 2 unknown.
  // (x=1, y=1): truth occ, estimate row 0 col 0 = free -> false traversable.
  // (x=1, y=0): truth free, estimate row 1 col 0 = occ -> false non-traversable.
  // (x=2, y=0): truth free, estimate row 1 col 1 = free -> right.
  const MapScore s = travd::score_map(estimate, truth);
  CHECK(s.cells_evaluated == 5);
  CHECK(s.unknown == 2);
  CHECK(s.wrong == 2);
  CHECK(s.false_traversable == 1);
  CHECK(s.false_non_traversable == 1);
  CHECK(s.wrong_pct() == Approx(40.0));
  CHECK(s.unknown_pct() == Approx(40.0));
  CHECK(s.false_traversable_pct() == Approx(20.0));
}

TEST_CASE("score_map handles origins that are inexact multiples of a 4 cm cell", "[io][map_score]") {
  constexpr double kCell = 0.04;
  // Truth covers world cells ix 10..19, iy -5..4; estimate ix -3..16, iy 2..6.
  // Overlap: ix 10..16 (7) x iy 2..4 (3) = 21 cells.
  const auto known = [](int ix, int iy) { return ((ix + iy) % 2 == 0) ? kFree : kOcc; };
  MapRaster truth = raster(10, 10, kCell, 10 * kCell, -5 * kCell, std::vector<std::uint8_t>(100));
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) truth.cells[truth.index(col, row)] = known(10 + col, 4 - row);
  }
  MapRaster estimate = raster(20, 5, kCell, -3 * kCell, 2 * kCell, std::vector<std::uint8_t>(100));
  for (int row = 0; row < 5; ++row) {
    for (int col = 0; col < 20; ++col) estimate.cells[estimate.index(col, row)] = known(-3 + col, 6 - row);
  }
  MapScore s = travd::score_map(estimate, truth);
  CHECK(s.cells_evaluated == 100);
  CHECK(s.unknown == 79);
  CHECK(s.wrong == 0);

  // Flip world cell (12, 3): estimate column 15, row 3.
  const std::size_t flipped = estimate.index(15, 3);
  REQUIRE(estimate.cells[flipped] == kOcc);  // (12 + 3) is odd
  estimate.cells[flipped] = kFree;
  s = travd::score_map(estimate, truth);
  CHECK(s.wrong == 1);
  CHECK(s.false_traversable == 1);
  CHECK(s.false_non_traversable == 0);
  CHECK(s.truth_non_traversable == 50);  // every odd (ix + iy) of the truth, seen or not
  CHECK(s.false_traversable_of_obstacles_pct() == Approx(2.0));
}

TEST_CASE("score_map refuses rasters it cannot compare", "[io][map_score]") {
  const MapRaster truth = raster(1, 1, 0.04, 0.0, 0.0, {kFree});
  SECTION("resolutions differ") {
    const MapRaster estimate = raster(1, 1, 0.05, 0.0, 0.0, {kFree});
    CHECK_THROWS_WITH(travd::score_map(estimate, truth), Contains("resolutions differ"));
    CHECK_THROWS_AS(travd::score_map(estimate, truth), std::invalid_argument);
  }
  SECTION("resolutions within 1e-9 are the same") {
    const MapRaster estimate = raster(1, 1, 0.04 + 5e-10, 0.0, 0.0, {kOcc});
    CHECK(travd::score_map(estimate, truth).wrong == 1);
  }
  SECTION("origins differ by a fraction of a cell") {
    const MapRaster estimate = raster(1, 1, 0.04, 0.01, 0.0, {kFree});
    CHECK_THROWS_WITH(travd::score_map(estimate, truth), Contains("whole cells"));
  }
  SECTION("cells do not match the size") {
    const MapRaster estimate = raster(2, 1, 0.04, 0.0, 0.0, {kFree});
    CHECK_THROWS_AS(travd::score_map(estimate, truth), std::invalid_argument);
  }
}

TEST_CASE("score_map with nothing to evaluate reports zero cells", "[io][map_score]") {
  const MapRaster truth = raster(2, 1, 0.04, 0.0, 0.0, {kUnk, kUnk});
  const MapScore s = travd::score_map(truth, truth);
  CHECK(s.cells_evaluated == 0);
  CHECK(s.wrong_pct() == 0.0);
  CHECK(s.unknown_pct() == 0.0);
  CHECK(s.false_traversable_of_obstacles_pct() == 0.0);
}

TEST_CASE("score_map: a truth without obstacles gives 0 % of obstacles, not a division by zero",
          "[io][map_score]") {
  const MapRaster truth = raster(2, 1, 0.04, 0.0, 0.0, {kFree, kFree});
  const MapRaster estimate = raster(2, 1, 0.04, 0.0, 0.0, {kFree, kOcc});
  const MapScore s = travd::score_map(estimate, truth);
  CHECK(s.truth_non_traversable == 0);
  CHECK(s.false_traversable == 0);
  CHECK(s.false_traversable_of_obstacles_pct() == 0.0);
  CHECK(s.wrong == 1);
}

TEST_CASE("format_score prints counts and percentages on one line", "[io][map_score]") {
  MapScore s;
  s.cells_evaluated = 200;
  s.truth_non_traversable = 40;
  s.wrong = 5;
  s.unknown = 10;
  s.false_traversable = 1;
  s.false_non_traversable = 4;
  const std::string line = travd::format_score(s);
  CHECK(line ==
        "evaluated 200 cells (40 non-traversable): wrong 2.50% (5), unknown 5.00% (10), false traversable "
        "0.50% of all cells (1), false traversable of obstacles 2.50% (1 of 40), false non-traversable 2.00% (4)");
}
