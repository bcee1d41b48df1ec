// `travd replay --frames-out DIR`: one picture per fused frame, the labelled
// depth image (the same pixels --frame-labels writes) beside the map so far;
// and the final map.png's robot and path. Runs the built travd and travd-sim.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>
#include <string>

#include "io/map_picture.hpp"
#include "support/png_read.hpp"

namespace {
namespace fs = std::filesystem;


std::set<travd::Rgb8> colours(const travd::RgbImage& image, int x0, int x1) {
  std::set<travd::Rgb8> out;
  for (int y = 0; y < image.height_px; ++y) {
    for (int x = x0; x < x1; ++x) out.insert(image.at(x, y));
  }
  return out;
}

}  // namespace

TEST_CASE("replay --frames-out writes a labels + map picture per frame", "[app][replay]") {
  std::random_device random;
  const fs::path dir = fs::temp_directory_path() / ("frames_out_" + std::to_string(random()));
  fs::create_directories(dir);
  const std::string sim = std::string(TRAVD_TEST_SIM) + " --scene lab --width 160 --height 120 --frames 12 --out " +
                          (dir / "seq").string() + " >/dev/null";
  REQUIRE(std::system(sim.c_str()) == 0);
  const std::string replay = std::string(TRAVD_TEST_TRAVD) + " replay " + (dir / "seq").string() + " --out " +
                             (dir / "out").string() + " --max-frames 5 --frame-labels --frames-out " +
                             (dir / "frames").string() + " --quiet >/dev/null";
  REQUIRE(std::system(replay.c_str()) == 0);

  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir / "frames")) ++files;
  CHECK(files == 5);

  // The map half: a 200 x 200 cell window at 1 px per cell (the depth image
  // is 120 px tall), with the robot and its path, and the legend below.
  travd::MapPicture window;
  window.width_cells = window.height_cells = 200;
  window.states.assign(200 * 200, 0);
  window.pixels_per_cell = 1;
  window.robot = travd::PlanarPose{};
  window.path_m = {{0.0, 0.0}};
  const travd::MapPictureLayout layout = travd::layout_map_picture(window);
  for (int i = 0; i < 5; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    INFO(name);
    const travd::RgbImage frame = travd::test::read_rgb_png(dir / "frames" / name);
    const travd::RgbImage labels = travd::test::read_rgb_png(dir / "out" / "labels" / name);
    REQUIRE(labels.width_px == 160);
    REQUIRE(labels.height_px == 120);
    CHECK(frame.width_px == 160 + layout.width_px);
    CHECK(frame.height_px == std::max(120, layout.height_px));
    // The left part is the labelled depth image, pixel for pixel.
    std::size_t differ = 0;
    for (int y = 0; y < 120; ++y) {
      for (int x = 0; x < 160; ++x) differ += frame.at(x, y) != labels.at(x, y);
    }
    CHECK(differ == 0);
    // The right part is the map so far: floor, obstacles, the robot.
    const std::set<travd::Rgb8> map = colours(frame, 160, frame.width_px);
    CHECK(map.count(travd::kTraversableRgb) == 1);
    CHECK(map.count(travd::kRobotRgb) == 1);
    CHECK(map.count(travd::kLegendTextRgb) == 1);
    if (i > 0) CHECK(map.count(travd::kPathRgb) == 1);  // a path needs two positions
  }

  const travd::RgbImage final_map = travd::test::read_rgb_png(dir / "out" / "map.png");
  const std::set<travd::Rgb8> final_colours = colours(final_map, 0, final_map.width_px);
  CHECK(final_colours.count(travd::kRobotRgb) == 1);
  CHECK(final_colours.count(travd::kPathRgb) == 1);
  CHECK(final_colours.count(travd::kBannerRgb) == 0);  // replay has no degraded state
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}
