#include <catch2/catch.hpp>

#include <limits>

#include "label/labeller.hpp"
#include "support/surfaces.hpp"

using travd::ColumnLabel;
using travd::FrameLabels;
using travd::Labeller;
using travd::LabelConfig;
using travd::SparseGrid;
using travd::Traversability;
using travd::test::Cloud;

namespace {

struct Labelled {
  SparseGrid grid{travd::GridConfig{0.04}};
  FrameLabels labels;
  const ColumnLabel* at(std::int32_t ix, std::int32_t iy) const {
    const auto c = grid.find_column(ix, iy);
    return c < 0 ? nullptr : &labels.columns[static_cast<std::size_t>(c)];
  }
  bool non_traversable(std::int32_t ix, std::int32_t iy) const {
    const ColumnLabel* l = at(ix, iy);
    REQUIRE(l != nullptr);
    return l->label == Traversability::kNonTraversable;
  }
  std::size_t count_non_traversable() const {
    std::size_t n = 0;
    for (const auto& l : labels.columns) n += l.label == Traversability::kNonTraversable;
    return n;
  }
};

Labelled run(const Cloud& cloud, const LabelConfig& config = {}) {
  Labelled out;
  out.grid.build_map_frame(cloud.points, cloud.normals);
  Labeller labeller(config, 0.04);
  labeller.label(out.grid, Eigen::Vector3d(0, 0, 1), out.labels);
  return out;
}

// A step of the given height at x = 0 (floor below for x < 0, platform for x >= 0).
Cloud step_scene(double height_m) {
  Cloud cloud;
  travd::test::add_plane(cloud, -1.0, 0.0, -0.5, 0.5, 0.0);
  travd::test::add_riser(cloud, 0.0, -0.5, 0.5, 0.0, height_m, -1.f);
  travd::test::add_plane(cloud, 0.0, 1.0, -0.5, 0.5, height_m);
  return cloud;
}

}  // namespace

TEST_CASE("a step 1 cm below z_max is traversable, 1 cm above it is not", "[label][step]") {
  const LabelConfig config;  // max_step_m 0.10, step_radius_m 0.10
  // The riser's normals are horizontal: keep the slope rule out of this test.
  LabelConfig no_slope = config;
  no_slope.max_slope_deg = 89.9;
  {
    const Labelled low = run(step_scene(config.max_step_m - 0.01), no_slope);
    CHECK(low.count_non_traversable() == 0);
  }
  {
    const Labelled high = run(step_scene(config.max_step_m + 0.01), no_slope);
    // Floor columns are ix <= -1, the platform (and the riser) ix >= 0. Column
    // centres are 4 cm apart, so a column sees the other level when one of its
    // columns lies within 10 cm: ix -2..1 do; -3 and 2 are 12 cm from the
    // nearest column of the other level.
    CHECK(high.non_traversable(-2, 0));
    CHECK(high.non_traversable(-1, 0));
    CHECK(high.non_traversable(0, 0));
    CHECK(high.non_traversable(1, 0));
    CHECK_FALSE(high.non_traversable(-3, 0));
    CHECK_FALSE(high.non_traversable(2, 0));
    CHECK_FALSE(high.non_traversable(-20, 0));
    CHECK_FALSE(high.non_traversable(20, 0));
    const ColumnLabel* edge = high.at(-1, 0);
    CHECK((edge->reasons & travd::kReasonStep) != 0);
  }
}

TEST_CASE("the step neighbourhood is horizontal, not a 3D ball", "[label][step]") {
  // Two single cells 11 cm apart in z and 8 cm apart in x: 13.6 cm in 3D, so a
  // ball of radius 10 cm would never see the step. The horizontal rule does.
  Cloud cloud;
  cloud.add({0.02f, 0.02f, 0.0f}, Eigen::Vector3f::UnitZ());
  cloud.add({0.10f, 0.02f, 0.11f}, Eigen::Vector3f::UnitZ());
  // And a third cell 12 cm away in x at the same height difference: outside d.
  cloud.add({-0.10f, 0.02f, 0.11f}, Eigen::Vector3f::UnitZ());
  const Labelled l = run(cloud);
  CHECK(l.non_traversable(0, 0));
  CHECK(l.non_traversable(2, 0));
  CHECK_FALSE(l.non_traversable(-3, 0));
}

TEST_CASE("a slope 1 degree under alpha_max is traversable, 1 degree over is not", "[label][slope]") {
  const LabelConfig config;  // 15 degrees
  {
    Cloud cloud;
    travd::test::add_ramp(cloud, 0.0, 1.0, -0.5, 0.5, config.max_slope_deg - 1.0);
    CHECK(run(cloud).count_non_traversable() == 0);
  }
  {
    Cloud cloud;
    travd::test::add_ramp(cloud, 0.0, 1.0, -0.5, 0.5, config.max_slope_deg + 1.0);
    const Labelled l = run(cloud);
    CHECK(l.count_non_traversable() == l.labels.columns.size());
    CHECK((l.at(10, 0)->reasons & travd::kReasonSlope) != 0);
    CHECK((l.at(10, 0)->reasons & travd::kReasonStep) == 0);
  }
}

TEST_CASE("the opening removes a 1-cell steep strip and keeps a 6-cell one", "[label][slope]") {
  // A flat floor whose normals are tilted 30 degrees in a strip of columns.
  auto strip_scene = [](int width_cells) {
    Cloud cloud;
    travd::test::add_plane(cloud, -1.0, 1.0, -0.5, 0.5, 0.0);
    const Eigen::Vector3f tilted(std::sin(0.5236f), 0.f, std::cos(0.5236f));
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      const int ix = static_cast<int>(std::floor(cloud.points[i].x() / 0.04));
      if (ix >= 0 && ix < width_cells) cloud.normals[i] = tilted;
    }
    return cloud;
  };
  {
    const Labelled one = run(strip_scene(1));
    CHECK(one.count_non_traversable() == 0);
    CHECK((one.at(0, 0)->reasons & travd::kReasonSlopeRaw) != 0);  // it was steep before the opening
  }
  {
    const Labelled two = run(strip_scene(2));
    CHECK(two.count_non_traversable() == 0);  // strips up to 2 * arm wide go
  }
  {
    const Labelled six = run(strip_scene(6));
    for (int ix = 0; ix < 6; ++ix) CHECK(six.non_traversable(ix, 0));
    CHECK_FALSE(six.non_traversable(-1, 0));
    CHECK_FALSE(six.non_traversable(6, 0));
    // 6 columns wide x 26 rows (y in [-0.5, 0.5) spans iy -13..12), all kept.
    CHECK(six.count_non_traversable() == 6 * 26);
  }
}

TEST_CASE("a closing (max then min, as Eq. 9-10 are printed) would keep the 1-cell strip", "[label][slope]") {
  // Documents why the filter is an opening: with the printed order the thin
  // strip survives. Computed here by hand on a 1D profile.
  const std::vector<int> steep = {0, 0, 1, 0, 0};
  std::vector<int> dilated(steep.size()), closed(steep.size());
  for (std::size_t i = 1; i + 1 < steep.size(); ++i) dilated[i] = std::max({steep[i - 1], steep[i], steep[i + 1]});
  for (std::size_t i = 1; i + 1 < steep.size(); ++i) closed[i] = std::min({dilated[i - 1], dilated[i], dilated[i + 1]});
  CHECK(closed[2] == 1);
  // ... while the labeller, which opens, removes it (previous test).
}

TEST_CASE("vehicle height: a low overhang blocks, a high one is discarded", "[label][height]") {
  LabelConfig config;  // robot_height_m 0.5
  {
    Cloud cloud;
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.0);
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.30);  // niche ceiling 30 cm up
    const Labelled l = run(cloud, config);
    CHECK(l.non_traversable(10, 10));
    CHECK((l.at(10, 10)->reasons & travd::kReasonOverhang) != 0);
    CHECK(l.at(10, 10)->kept_cells == 2);
  }
  {
    Cloud cloud;
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.0);
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.80);  // table top 80 cm up
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.85);  // and something on it
    const Labelled l = run(cloud, config);
    CHECK(l.count_non_traversable() == 0);
    CHECK(l.at(10, 10)->kept_cells == 1);
    CHECK(l.at(10, 10)->height_m == Approx(0.0).margin(1e-6));
  }
}

TEST_CASE("range is the distance from the camera to the column's top kept cell", "[label]") {
  Cloud cloud;
  cloud.add({3.02f, 0.02f, 0.0f}, Eigen::Vector3f::UnitZ());
  Labelled out;
  out.grid.build_map_frame(cloud.points, cloud.normals);
  Labeller labeller(LabelConfig{}, 0.04);
  labeller.label(out.grid, Eigen::Vector3d(0.02, 0.02, 4.0), out.labels);
  REQUIRE(out.labels.columns.size() == 1);
  CHECK(out.labels.columns[0].range_m == Approx(5.0).epsilon(1e-5));
}

TEST_CASE("cells below min_points_per_cell are ignored", "[label]") {
  Cloud cloud;
  travd::test::add_plane(cloud, 0.0, 0.4, 0.0, 0.4, 0.0);
  cloud.add({0.22f, 0.22f, 0.30f}, Eigen::Vector3f::UnitZ());  // one flying pixel 30 cm up
  LabelConfig config;
  config.min_points_per_cell = 1;
  CHECK(run(cloud, config).count_non_traversable() > 0);
  config.min_points_per_cell = 2;
  CHECK(run(cloud, config).count_non_traversable() == 0);
}

TEST_CASE("a drop edge makes the columns within step_radius_m of its hidden lower level steps", "[label][drop]") {
  // Only a 15 cm platform is seen; the floor beyond its edge at x = 1 m lies in
  // the edge's shadow. The drop edge says the floor (z = 0) starts in column 25.
  Cloud cloud;
  travd::test::add_plane(cloud, 0.0, 1.0, -0.2, 0.2, 0.15);
  const travd::DropEdge drop{25, 0, 0.15f, 0.0f};
  SparseGrid grid(travd::GridConfig{0.04});
  grid.build_map_frame(cloud.points, cloud.normals);
  FrameLabels labels;
  Labeller(LabelConfig{}, 0.04).label(grid, Eigen::Vector3d(0, 0, 1), labels, std::span(&drop, 1));
  auto at = [&](int ix) { return labels.columns[static_cast<std::size_t>(grid.find_column(ix, 0))]; };
  CHECK(at(24).label == Traversability::kNonTraversable);
  CHECK((at(24).reasons & travd::kReasonDrop) != 0);
  CHECK(at(23).label == Traversability::kNonTraversable);
  CHECK(at(22).label == Traversability::kTraversable);  // 12 cm from column 25

  LabelConfig paper;
  paper.detect_drops = false;
  Labeller(paper, 0.04).label(grid, Eigen::Vector3d(0, 0, 1), labels, std::span(&drop, 1));
  CHECK(at(24).label == Traversability::kTraversable);
}

namespace {
// A level camera 0.5 m up: optical (x right, y down, z ahead) to map (x ahead, y left, z up).
travd::CameraToMap level_camera_half_metre_up() {
  travd::CameraToMap camera_to_map = travd::CameraToMap::Identity();
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  camera_to_map.linear() = r;
  camera_to_map.translation() = Eigen::Vector3d(0, 0, 0.5);
  return camera_to_map;
}
}  // namespace

TEST_CASE("find_drop_edges finds a depth jump whose far side is lower", "[label][drop]") {
  // A level camera 0.5 m up; pixel 0 sees a platform top 1 m ahead at 0.15 m,
  // pixel 1 the floor 1.5 m ahead: a 15 cm drop seen across its shadow.
  travd::NormalImage image;
  image.resize(2, 1);
  image.points_m[0] = Eigen::Vector3f(0.0f, 0.35f, 1.0f);
  image.points_m[1] = Eigen::Vector3f(0.0f, 0.5f, 1.5f);
  const travd::CameraToMap camera_to_map = level_camera_half_metre_up();
  std::vector<travd::DropEdge> drops;
  travd::find_drop_edges(image, camera_to_map, 0.04, 0.10, 0.03, drops);
  REQUIRE(drops.size() == 1);
  CHECK(drops[0].ix == 25);  // half a cell beyond x = 1.0 towards the drop
  CHECK(drops[0].iy == 0);
  CHECK(drops[0].near_z_m == Approx(0.15f).margin(1e-5));
  CHECK(drops[0].low_z_m == Approx(0.0f).margin(1e-5));
  // 9 cm lower is a step the robot can take: no drop.
  image.points_m[0] = Eigen::Vector3f(0.0f, 0.41f, 1.0f);
  travd::find_drop_edges(image, camera_to_map, 0.04, 0.10, 0.03, drops);
  CHECK(drops.empty());
}

TEST_CASE("drop edges and cut columns beyond the grid's index range are skipped, not wrapped", "[label][drop]") {
  // An absurd pose (1e300 m, as a hostile odometry datagram once gave) put
  // every point beyond any representable cell; the edges once came out at
  // INT_MIN and the neighbour offsets overflowed (undefined behaviour).
  travd::NormalImage image;
  image.resize(2, 1);
  image.points_m[0] = Eigen::Vector3f(0.0f, 0.35f, 1.0f);
  image.points_m[1] = Eigen::Vector3f(0.0f, 0.5f, 1.5f);
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  for (const double x_m : {1e300, -1e300, 1e7, -1e7}) {
    INFO("camera at x = " << x_m << " m");
    travd::CameraToMap camera_to_map = travd::CameraToMap::Identity();
    camera_to_map.linear() = r;
    camera_to_map.translation() = Eigen::Vector3d(x_m, 0, 0.5);
    std::vector<travd::DropEdge> drops;
    travd::find_drop_edges(image, camera_to_map, 0.04, 0.10, 0.03, drops);
    CHECK(drops.empty());
    std::vector<travd::TruncatedColumn> truncated;
    travd::find_truncated_columns(image, camera_to_map, 0.04, truncated);
    CHECK(truncated.empty());
  }
  // 40 km (1e6 cells) is still inside the range: found as at the origin.
  travd::CameraToMap near_limit = travd::CameraToMap::Identity();
  near_limit.linear() = r;
  near_limit.translation() = Eigen::Vector3d(40000.0, 0, 0.5);
  std::vector<travd::DropEdge> drops;
  travd::find_drop_edges(image, near_limit, 0.04, 0.10, 0.03, drops);
  REQUIRE(drops.size() == 1);
  CHECK(drops[0].ix == 1000025);
}

TEST_CASE("no traversable verdict next to a column cut by the image border", "[label][truncated]") {
  travd::NormalImage image;
  image.resize(3, 3);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 3; ++u) image.points_m[static_cast<std::size_t>(v * 3 + u)] = Eigen::Vector3f(0.3f * float(u), 0.3f * float(v), 0.0f);
  std::vector<travd::TruncatedColumn> truncated;
  travd::find_truncated_columns(image, travd::CameraToMap::Identity(), 0.04, truncated);
  CHECK(truncated.size() == 8);  // every pixel but the centre
  for (const auto& t : truncated) CHECK_FALSE((t.ix == 7 && t.iy == 7));

  Cloud cloud;
  travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.0);
  travd::test::add_plane(cloud, 0.0, 0.04, 0.8, 1.0, 0.3);  // a post at ix 0, iy 20..24
  SparseGrid grid(travd::GridConfig{0.04});
  grid.build_map_frame(cloud.points, cloud.normals);
  const travd::TruncatedColumn cut{10, 10};
  FrameLabels labels;
  Labeller(LabelConfig{}, 0.04).label(grid, Eigen::Vector3d(0, 0, 1), labels, {}, std::span(&cut, 1));
  auto at = [&](int ix, int iy) { return labels.columns[static_cast<std::size_t>(grid.find_column(ix, iy))]; };
  CHECK_FALSE(at(10, 12).conclusive);   // 8 cm away
  CHECK(at(10, 12).label == Traversability::kTraversable);
  CHECK(at(10, 13).conclusive);         // 12 cm away
  CHECK(at(1, 21).label == Traversability::kNonTraversable);  // a step is evidence anyway
  CHECK(at(1, 21).conclusive);
}

TEST_CASE("shadow edges: no return or a lower far side beyond a near pixel", "[label][truncated][shadow]") {
  // A level camera 0.5 m up, as in the drop test. Every pixel sees a counter
  // top 1 m ahead at 0.15 m (column 25, 0) but interior pixel (2, 1), what lies
  // beyond (1, 1), and the border pixel (3, 1) after it.
  travd::NormalImage image;
  image.resize(4, 4);
  const auto far_i = std::size_t{4 + 2};
  for (auto& p : image.points_m) p = Eigen::Vector3f(0.0f, 0.35f, 1.0f);
  image.points_m[far_i] = image.points_m[far_i + 1] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  const travd::CameraToMap camera_to_map = level_camera_half_metre_up();
  std::vector<travd::TruncatedColumn> out;
  std::vector<travd::DropEdge> drops;
  const auto find = [&](double max_range_m) {
    out.clear();
    travd::find_drop_edges(image, camera_to_map, 0.04, 0.10, 0.03, drops, &out, max_range_m);
  };
  // Nothing returned beyond, nor from the pixel after: the near column, seen whole.
  find(3.0);
  REQUIRE(out.size() == 1);
  CHECK(out[0].ix == 25);
  CHECK(out[0].iy == 0);
  CHECK(out[0].seen_whole);
  // Beyond the range limit: left alone (the far floor at the end of the range).
  find(1.0);
  CHECK(out.empty());
  // A lone dropout (the pixel after it returned): no shadow.
  image.points_m[far_i + 1] = Eigen::Vector3f(0.0f, 0.35f, 1.02f);
  find(3.0);
  CHECK(out.empty());
  image.points_m[far_i + 1] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  // The floor 1.5 m ahead, lower: a shadow (and a drop), whatever the height
  // difference; both its sides, the near column and the far one (x = 1.5 m).
  image.points_m[far_i] = Eigen::Vector3f(0.0f, 0.5f, 1.5f);
  find(3.0);
  REQUIRE(out.size() == 2);
  CHECK(out[0].ix == 25);
  CHECK(out[1].ix == 37);
  CHECK(out[1].iy == 0);
  CHECK(out[1].seen_whole);
  CHECK(drops.size() == 1);
  find(1.2);  // the far side beyond the range limit: the near side alone
  REQUIRE(out.size() == 1);
  CHECK(out[0].ix == 25);
  find(0.0);  // off: the drop alone
  CHECK(out.empty());
  CHECK(drops.size() == 1);
  image.points_m[far_i] = Eigen::Vector3f(0.0f, 0.40f, 1.5f);  // 5 cm lower: a narrow ditch's far wall
  find(3.0);
  CHECK(out.size() == 2);
  image.points_m[far_i] = Eigen::Vector3f(0.0f, 0.36f, 1.5f);  // 1 cm lower: the same surface at a slant
  find(3.0);
  CHECK(out.empty());
  // A wall behind, higher than the near pixel: no shadow of a drop.
  image.points_m[far_i] = Eigen::Vector3f(0.0f, 0.2f, 1.5f);
  find(3.0);
  CHECK(out.empty());
  // No jump (the same surface): nothing.
  image.points_m[far_i] = Eigen::Vector3f(0.0f, 0.36f, 1.01f);
  find(3.0);
  CHECK(out.empty());
  // A column cut by the border as well stays a border entry.
  image.points_m[far_i] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  out.assign(1, travd::TruncatedColumn{25, 0});
  travd::find_drop_edges(image, camera_to_map, 0.04, 0.10, 0.03, drops, &out, 3.0);
  REQUIRE(out.size() == 1);
  CHECK_FALSE(out[0].seen_whole);
}

TEST_CASE("a shadow edge's near column keeps its height, its neighbours get no verdict", "[label][truncated][shadow]") {
  Cloud cloud;
  travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.0);
  SparseGrid grid(travd::GridConfig{0.04});
  grid.build_map_frame(cloud.points, cloud.normals);
  FrameLabels labels;
  auto at = [&](int ix, int iy) { return labels.columns[static_cast<std::size_t>(grid.find_column(ix, iy))]; };
  for (const bool seen_whole : {false, true}) {
    INFO("seen_whole " << seen_whole);
    const travd::TruncatedColumn edge{10, 10, seen_whole};
    Labeller(LabelConfig{}, 0.04).label(grid, Eigen::Vector3d(0, 0, 1), labels, {}, std::span(&edge, 1));
    CHECK(((at(10, 10).reasons & travd::kReasonTruncated) != 0) == !seen_whole);
    CHECK_FALSE(at(10, 10).conclusive);
    CHECK_FALSE(at(10, 12).conclusive);  // 8 cm away
    CHECK(at(10, 13).conclusive);        // 12 cm away
  }
}

// Boundaries exactly at the limits (issue 9: a '>' turned into '>=' must fail
// here). The paper: a step of z_max is one "the vehicle can climb" (Eq. 7's
// test is "larger than z_max"), and an obstacle is discarded when its gap to
// the one below is "larger than the height of the platform" -- so a step of
// exactly max_step_m is traversable and a gap of exactly robot_height_m
// blocks. Heights are dyadic (exact in float) so "exactly" is exact: every
// cell's mean z is the plane's z to the last bit.
TEST_CASE("a step of exactly max_step_m is climbable, one 1/64 m higher is not", "[label][step][boundary]") {
  LabelConfig config;
  config.max_step_m = 0.125;
  config.max_slope_deg = 89.9;  // no riser here, but keep the slope rule out of it
  const auto two_levels = [](double height_m) {
    Cloud cloud;
    travd::test::add_plane(cloud, -1.0, 0.0, -0.5, 0.5, 0.0);
    travd::test::add_plane(cloud, 0.0, 1.0, -0.5, 0.5, height_m);
    return cloud;
  };
  {
    const Labelled at = run(two_levels(0.125), config);
    // The lower column sees a higher neighbour (nb_hi - own min) and the upper
    // one a lower neighbour (own max - nb_lo): both comparisons at equality.
    CHECK_FALSE(at.non_traversable(-1, 0));
    CHECK_FALSE(at.non_traversable(0, 0));
    CHECK(at.count_non_traversable() == 0);
  }
  {
    const Labelled above = run(two_levels(0.125 + 1.0 / 64.0), config);
    CHECK(above.non_traversable(-1, 0));
    CHECK(above.non_traversable(0, 0));
  }
}

TEST_CASE("a free gap of exactly robot_height_m blocks, one 1/64 m taller does not", "[label][height][boundary]") {
  LabelConfig config;
  config.robot_height_m = 0.5;
  const auto gap = [](double ceiling_m) {
    Cloud cloud;
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, 0.0);
    travd::test::add_plane(cloud, 0.0, 1.0, 0.0, 1.0, ceiling_m);
    return cloud;
  };
  {
    const Labelled at = run(gap(0.5), config);
    REQUIRE(at.at(10, 10) != nullptr);
    CHECK(at.at(10, 10)->kept_cells == 2);  // the ceiling is kept: it can touch the robot
    CHECK(at.non_traversable(10, 10));
    CHECK((at.at(10, 10)->reasons & travd::kReasonOverhang) != 0);
  }
  {
    const Labelled above = run(gap(0.5 + 1.0 / 64.0), config);
    CHECK(above.at(10, 10)->kept_cells == 1);
    CHECK(above.count_non_traversable() == 0);
  }
}
