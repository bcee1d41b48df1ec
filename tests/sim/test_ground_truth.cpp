// Ground truth from the geometry: surface sampling, the labels of simple
// scenes (a 15 cm box, ramps, overhangs), rasterisation, and a whole
// (tiny) simulator run.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <string>

#include "io/test_files.hpp"
#include "sim/ground_truth.hpp"
#include "sim/simulation.hpp"
#include "core/angles.hpp"

using travd::ColumnLabel;
using travd::Traversability;
using travd::sim::Box;
using travd::sim::GroundTruth;
using travd::sim::Ramp;
using travd::sim::RampAxis;
using travd::sim::SampleRegion;
using travd::sim::Scene;

namespace {

constexpr double kCellM = 0.04;

SampleRegion square(double min_m, double max_m) {
  return SampleRegion{Eigen::Vector2d::Constant(min_m), Eigen::Vector2d::Constant(max_m)};
}

std::int32_t cell(double coordinate_m) { return static_cast<std::int32_t>(std::floor(coordinate_m / kCellM)); }

// Label of the column holding world point (x, y); fails the test when absent.
Traversability label_at(const GroundTruth& truth, double x, double y) {
  const ColumnLabel* label = truth.find(cell(x), cell(y));
  INFO("column at (" << x << ", " << y << ")");
  REQUIRE(label != nullptr);
  return label->label;
}

}  // namespace

TEST_CASE("sim ground truth sampling: hidden floor and shared faces are not surfaces", "[sim][groundtruth]") {
  Scene scene;
  scene.name = "two steps";
  scene.boxes.push_back(Box{{1.0, 1.0, 0.0}, {1.5, 2.0, 0.03}});
  scene.boxes.push_back(Box{{1.5, 1.0, 0.0}, {2.0, 2.0, 0.07}});
  const auto samples = travd::sim::sample_scene_surfaces(scene, square(0.0, 3.0), 0.01);
  REQUIRE(samples.points_m.size() == samples.normals.size());
  std::size_t floor_samples = 0, riser_samples = 0;
  for (std::size_t i = 0; i < samples.points_m.size(); ++i) {
    const Eigen::Vector3d p = samples.points_m[i].cast<double>();
    const Eigen::Vector3d n = samples.normals[i].cast<double>();
    CHECK(n.norm() == Approx(1.0));
    const bool in_footprint = p.x() > 1.0 && p.x() < 2.0 && p.y() > 1.0 && p.y() < 2.0;
    if (p.z() < 0.0005) {
      ++floor_samples;
      CHECK_FALSE(in_footprint);
    }
    CHECK(n.z() > -0.5);  // no bottom faces: both boxes rest on the floor
    if (std::abs(p.x() - 1.5) < 0.001 && in_footprint) {
      // Only the 4 cm of the taller step's riser above the lower step remain.
      CHECK(p.z() > 0.03);
      CHECK(n.x() == Approx(-1.0));
      ++riser_samples;
    }
  }
  CHECK(floor_samples == Approx(8.0 / 1e-4).epsilon(0.01));
  CHECK(riser_samples == Approx(100 * 4).epsilon(0.05));
}

TEST_CASE("sim ground truth: a 15 cm box on the floor", "[sim][groundtruth]") {
  Scene scene;
  scene.name = "box";
  scene.boxes.push_back(Box{{1.0, 1.0, 0.0}, {1.6, 1.6, 0.15}});
  const GroundTruth truth = travd::sim::compute_ground_truth(scene, square(0.0, 2.6), {});

  // Box top, away from the edges: traversable.
  CHECK(label_at(truth, 1.30, 1.30) == Traversability::kTraversable);
  // Edge columns of the box (the riser falls into them) and floor columns
  // whose centres lie within the step radius of them: non-traversable.
  for (const double x : {1.01, 1.59}) CHECK(label_at(truth, x, 1.30) == Traversability::kNonTraversable);
  for (const double y : {1.01, 1.59}) CHECK(label_at(truth, 1.30, y) == Traversability::kNonTraversable);
  for (const double d : {0.01, 0.05}) {
    CHECK(label_at(truth, 1.0 - d, 1.30) == Traversability::kNonTraversable);
    CHECK(label_at(truth, 1.6 + d, 1.30) == Traversability::kNonTraversable);
    CHECK(label_at(truth, 1.30, 1.0 - d) == Traversability::kNonTraversable);
    CHECK(label_at(truth, 1.30, 1.6 + d) == Traversability::kNonTraversable);
  }
  // Floor well away from it: traversable.
  for (const double x : {0.3, 0.7, 2.0, 2.3}) CHECK(label_at(truth, x, 1.30) == Traversability::kTraversable);
  CHECK(label_at(truth, 0.3, 0.3) == Traversability::kTraversable);
}

TEST_CASE("sim ground truth: a 3 cm box is climbable everywhere", "[sim][groundtruth]") {
  Scene scene;
  scene.name = "low box";
  scene.boxes.push_back(Box{{1.0, 1.0, 0.0}, {1.6, 1.6, 0.03}});
  const GroundTruth truth = travd::sim::compute_ground_truth(scene, square(0.0, 2.6), {});
  for (const double x : {0.95, 0.99, 1.01, 1.3, 1.59, 1.61}) {
    CHECK(label_at(truth, x, 1.30) == Traversability::kTraversable);
  }
}

TEST_CASE("sim ground truth: 8 deg ramp traversable, 25 deg ramp not", "[sim][groundtruth]") {
  Scene scene;
  scene.name = "ramps";
  const double shallow = 1.0 * std::tan(travd::radians_from_degrees(8.0));
  const double steep = 0.5 * std::tan(travd::radians_from_degrees(25.0));
  scene.ramps.push_back(Ramp{{1.0, 1.0}, {2.0, 1.6}, 0.0, shallow, RampAxis::kX});
  scene.ramps.push_back(Ramp{{1.0, 2.4}, {1.5, 3.0}, 0.0, steep, RampAxis::kX});
  const GroundTruth truth = travd::sim::compute_ground_truth(scene, square(0.0, 3.6), {});
  for (const double x : {1.2, 1.5, 1.8}) CHECK(label_at(truth, x, 1.3) == Traversability::kTraversable);
  for (const double x : {1.15, 1.25, 1.35}) CHECK(label_at(truth, x, 2.7) == Traversability::kNonTraversable);
}

TEST_CASE("sim ground truth: a 0.35 m overhang blocks the floor under it, a 0.8 m one does not",
          "[sim][groundtruth]") {
  Scene scene;
  scene.name = "overhangs";
  scene.overhangs.push_back(Box{{1.0, 1.0, 0.35}, {1.8, 1.8, 0.42}});
  scene.overhangs.push_back(Box{{1.0, 2.6, 0.80}, {1.8, 3.4, 0.87}});
  const GroundTruth truth = travd::sim::compute_ground_truth(scene, square(0.0, 4.0), {});
  CHECK(label_at(truth, 1.4, 1.4) == Traversability::kNonTraversable);
  CHECK(label_at(truth, 1.4, 3.0) == Traversability::kTraversable);
  CHECK(label_at(truth, 0.5, 1.4) == Traversability::kTraversable);
}

TEST_CASE("sim ground truth raster: covered columns only, row 0 at the top", "[sim][groundtruth]") {
  Scene scene;
  scene.name = "raster";
  scene.boxes.push_back(Box{{1.0, 1.0, 0.0}, {1.6, 1.6, 0.15}});
  const GroundTruth truth = travd::sim::compute_ground_truth(scene, square(0.0, 2.6), {});
  travd::sim::CoverageMask coverage(kCellM, 0, 0, 65, 65);
  coverage.mark({0.41, 0.81, 0.0});  // column (10, 20): floor, traversable
  coverage.mark({1.01, 1.31, 0.15}); // column (25, 32): box edge
  coverage.mark({0.45, 1.31, 0.0});  // column (11, 32): floor
  const travd::MapRaster raster = travd::sim::ground_truth_raster(truth, coverage);
  REQUIRE(raster.width_px == 25 - 10 + 1);
  REQUIRE(raster.height_px == 32 - 20 + 1);
  CHECK(raster.resolution_m == Approx(kCellM));
  CHECK(raster.origin_x_m == Approx(10 * kCellM));
  CHECK(raster.origin_y_m == Approx(20 * kCellM));
  CHECK(raster.cells[raster.index(0, raster.height_px - 1)] == travd::kMapTraversable);   // (10, 20)
  CHECK(raster.cells[raster.index(15, 0)] == travd::kMapNonTraversable);                  // (25, 32)
  CHECK(raster.cells[raster.index(1, 0)] == travd::kMapTraversable);                      // (11, 32)
  CHECK(raster.cells[raster.index(5, 5)] == travd::kMapUnknown);                          // not covered
  std::size_t known = 0;
  for (const auto v : raster.cells) known += v != travd::kMapUnknown ? 1u : 0u;
  CHECK(known == 3);
}

TEST_CASE("sim simulation: a tiny run writes a consistent sequence and ground truth", "[sim][simulation]") {
  travd::test::TempDir dir;
  travd::sim::SceneSetup setup = travd::sim::make_scene("lab");
  travd::sim::SimulationConfig config;
  config.width_px = 64;
  config.height_px = 48;
  config.frames = 3;
  const auto report = travd::sim::run_simulation(setup, config, dir.path());
  CHECK(report.frames == 3);
  CHECK(report.valid_pixel_fraction > 0.5);
  CHECK(report.covered_columns > 50);
  CHECK(report.truth_traversable > 0);

  std::ifstream depth_list(dir.file("depth.txt"));
  std::string line;
  int frames = 0;
  while (std::getline(depth_list, line)) frames += (!line.empty() && line[0] != '#') ? 1 : 0;
  CHECK(frames == 3);
  CHECK(std::filesystem::exists(dir.file("depth/000002.png")));
  CHECK(std::filesystem::exists(dir.file("groundtruth_map.pgm")));
  const travd::MapRaster truth = travd::read_map(dir.file("groundtruth_map.yaml"));
  std::size_t known = 0;
  for (const auto v : truth.cells) known += v != travd::kMapUnknown ? 1u : 0u;
  CHECK(known == report.truth_traversable + report.truth_non_traversable);
  CHECK_THROWS_WITH(travd::sim::make_scene("moon"), Catch::Contains("--scene"));
}
