// The labeller's neighbourhoods (label/neighbourhood.hpp): the step rule's
// disc, the opening's cross, and the iterator that visits the grid's columns.
#include <catch2/catch.hpp>

#include <algorithm>
#include <utility>
#include <vector>

#include "label/neighbourhood.hpp"

using travd::ColumnOffset;

namespace {

std::vector<std::pair<int, int>> pairs(const std::vector<ColumnOffset>& offsets) {
  std::vector<std::pair<int, int>> out;
  for (const ColumnOffset& o : offsets) out.emplace_back(o.dx, o.dy);
  return out;
}

}  // namespace

TEST_CASE("the disc holds the columns whose centres lie within the radius, centre included", "[label][neighbourhood]") {
  // The default config: 0.10 m / 0.04 m = 2.5 cells; dx^2 + dy^2 <= 6.25.
  const auto disc = pairs(travd::disc_offsets(0.10 / 0.04));
  CHECK(disc.size() == 21);  // 1 + 4 (d=1) + 4 (diagonal 1) + 4 (d=2) + 8 (2,1)
  CHECK(disc.front() == std::pair{-1, -2});
  CHECK(disc.back() == std::pair{1, 2});
  CHECK(std::count(disc.begin(), disc.end(), std::pair{0, 0}) == 1);
  CHECK(std::count(disc.begin(), disc.end(), std::pair{2, 2}) == 0);
  // Exactly on the radius counts, whatever the rounding of the division.
  CHECK(pairs(travd::disc_offsets(0.12 / 0.04)).size() == 29);  // r = 3: 21 + (0,+-3), (+-3,0), (+-2,+-2)
  CHECK(pairs(travd::disc_offsets(0.0)) == std::vector<std::pair<int, int>>{{0, 0}});
}

TEST_CASE("the cross has four arms of arm cells, the centre excluded", "[label][neighbourhood]") {
  CHECK(pairs(travd::cross_offsets(2)) ==
        std::vector<std::pair<int, int>>{{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {2, 0}, {-2, 0}, {0, 2}, {0, -2}});
  CHECK(travd::cross_offsets(0).empty());
}

TEST_CASE("for_each_column_at and for_each_column_slot_at visit the offsets in order", "[label][neighbourhood]") {
  // Points in three columns of 4 cm: (0,0), (1,0), (0,-2).
  travd::SparseGrid grid{travd::GridConfig{0.04}};
  const std::vector<Eigen::Vector3f> points{{0.02f, 0.02f, 0.0f}, {0.06f, 0.02f, 0.0f}, {0.02f, -0.06f, 0.0f}};
  const std::vector<Eigen::Vector3f> normals(points.size(), Eigen::Vector3f(0, 0, 1));
  grid.build_map_frame(points, normals);
  REQUIRE(grid.columns().size() == 3);

  std::vector<std::pair<int, int>> visited;
  travd::for_each_column_at(grid, 0, 0, travd::cross_offsets(2), [&](std::size_t k) {
    visited.emplace_back(grid.columns()[k].ix, grid.columns()[k].iy);
  });
  CHECK(visited == std::vector<std::pair<int, int>>{{1, 0}, {0, -2}});

  // The slot loop visits every offset, absent columns as the given index.
  constexpr std::size_t kAbsent = 99;
  std::vector<std::pair<int, int>> slots;
  travd::for_each_column_slot_at(grid, 0, 0, travd::cross_offsets(2), kAbsent, [&](std::size_t k) {
    if (k == kAbsent) {
      slots.emplace_back(99, 99);
    } else {
      slots.emplace_back(grid.columns()[k].ix, grid.columns()[k].iy);
    }
  });
  // cross_offsets(2): (1,0) (-1,0) (0,1) (0,-1) (2,0) (-2,0) (0,2) (0,-2).
  CHECK(slots == std::vector<std::pair<int, int>>{{1, 0}, {99, 99}, {99, 99}, {99, 99},
                                                  {99, 99}, {99, 99}, {99, 99}, {0, -2}});
}
