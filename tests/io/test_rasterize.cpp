#include <catch2/catch.hpp>
#include <stdexcept>

#include "io/map_files.hpp"
#include "io/map_score.hpp"
#include "io/test_files.hpp"

using travd::CellState;
using travd::MapRaster;
using travd::Traversability;
using travd::TraversabilityMap;

namespace {

constexpr double kCell = 0.04;

std::uint8_t code(CellState s) { return static_cast<std::uint8_t>(s); }

// Three cells, one of each observed state. Eq. 13 at 0.5 m gives P = 0.5 -+ 0.44
// (past the clamps); one observation at 10 m gives P = 0.5 + 1/102, inside the
// default unknown band of 0.1.
TraversabilityMap three_cell_map() {
  TraversabilityMap map(travd::FuseConfig{}, kCell);
  for (int i = 0; i < 5; ++i) {
    map.update(2, -1, Traversability::kTraversable, 0.5, 0.0f);
    map.update(4, 1, Traversability::kNonTraversable, 0.5, 0.1f);
  }
  map.update(3, 0, Traversability::kNonTraversable, 10.0, 0.0f);
  return map;
}

}  // namespace

TEST_CASE("rasterize covers the bounds plus the margin, row 0 at the top", "[io][rasterize]") {
  const TraversabilityMap map = three_cell_map();
  REQUIRE(map.state(2, -1) == CellState::kTraversable);
  REQUIRE(map.state(4, 1) == CellState::kNonTraversable);
  REQUIRE(map.state(3, 0) == CellState::kUnknown);

  const MapRaster r = travd::rasterize(map, 2);
  // Bounds ix 2..4, iy -1..1 -> 3x3, plus 2 on each side.
  REQUIRE(r.width_px == 7);
  REQUIRE(r.height_px == 7);
  CHECK(r.resolution_m == kCell);
  CHECK(r.origin_x_m == Approx(0 * kCell));
  CHECK(r.origin_y_m == Approx(-3 * kCell));
  REQUIRE(r.cells.size() == 49);
  REQUIRE(r.state.size() == 49);

  // Top row is iy = 1 + 2 = 3; column 0 is ix = 0.
  const std::size_t traversable = r.index(2, 4);      // (2, -1)
  const std::size_t non_traversable = r.index(4, 2);  // (4, 1)
  const std::size_t unknown = r.index(3, 3);          // (3, 0)
  for (std::size_t i = 0; i < r.cells.size(); ++i) {
    if (i == traversable) {
      CHECK(r.cells[i] == travd::kMapTraversable);
      CHECK(r.state[i] == code(CellState::kTraversable));
    } else if (i == non_traversable) {
      CHECK(r.cells[i] == travd::kMapNonTraversable);
      CHECK(r.state[i] == code(CellState::kNonTraversable));
    } else if (i == unknown) {
      CHECK(r.cells[i] == travd::kMapUnknown);
      CHECK(r.state[i] == code(CellState::kUnknown));
    } else {
      CHECK(r.cells[i] == travd::kMapUnknown);
      CHECK(r.state[i] == code(CellState::kUnobserved));
    }
  }
}

TEST_CASE("rasterize places cells at their world position", "[io][rasterize]") {
  // The lower-left corner of raster cell (column c, bottom-row b) is
  // origin + (c, b) * cell; map cell (ix, iy) starts at (ix, iy) * cell.
  const TraversabilityMap map = three_cell_map();
  const MapRaster r = travd::rasterize(map, 0);
  REQUIRE(r.width_px == 3);
  REQUIRE(r.height_px == 3);
  const int column = 0, row = 2;  // ix 2, iy -1
  CHECK(r.origin_x_m + column * kCell == Approx(2 * kCell));
  CHECK(r.origin_y_m + (r.height_px - 1 - row) * kCell == Approx(-1 * kCell));
  CHECK(r.cells[r.index(column, row)] == travd::kMapTraversable);
}

TEST_CASE("rasterize of an empty map is a small unobserved square", "[io][rasterize]") {
  const TraversabilityMap map(travd::FuseConfig{}, kCell);
  const MapRaster r = travd::rasterize(map, 2);
  CHECK(r.width_px == 4);
  CHECK(r.height_px == 4);
  CHECK(r.origin_x_m == Approx(-2 * kCell));
  CHECK(r.origin_y_m == Approx(-2 * kCell));
  CHECK(r.cells == std::vector<std::uint8_t>(16, travd::kMapUnknown));
  CHECK(r.state == std::vector<std::uint8_t>(16, code(CellState::kUnobserved)));
  CHECK_THROWS_AS(travd::rasterize(map, -1), std::invalid_argument);
}

TEST_CASE("an exported map scores perfectly against itself read back", "[io][rasterize]") {
  travd::test::TempDir tmp;
  const MapRaster r = travd::rasterize(three_cell_map(), 3);
  travd::write_map(r, tmp.path().string(), "fused");
  const MapRaster back = travd::read_map(tmp.file("fused.yaml"));
  const travd::MapScore s = travd::score_map(r, back);
  CHECK(s.cells_evaluated == 2);
  CHECK(s.wrong == 0);
  CHECK(s.unknown == 0);
}
