// The map picture (map.png, travctl snapshot, replay --frames-out): robot,
// heading arrow, path, scale bar, legend and degraded banner where the layout
// says they are, in their colours; and the bitmap font.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "io/bitmap_font.hpp"
#include "io/map_picture.hpp"

using travd::CellState;
using travd::MapPicture;
using travd::Rgb8;

namespace {

// 100 x 60 cells of 5 cm, all traversable but one non-traversable column;
// 8 px per cell (800 px wide), origin (-1, -2) m.
MapPicture sample() {
  MapPicture p;
  p.width_cells = 100;
  p.height_cells = 60;
  p.cell_m = 0.05;
  p.origin_x_m = -1.0;
  p.origin_y_m = -2.0;
  p.states.assign(100 * 60, static_cast<std::uint8_t>(CellState::kTraversable));
  for (int row = 0; row < 60; ++row) p.states[static_cast<std::size_t>(row * 100 + 90)] = static_cast<std::uint8_t>(CellState::kNonTraversable);
  return p;
}

Rgb8 at(const travd::RgbImage& image, const std::array<double, 2>& xy) {
  return image.at(static_cast<int>(std::floor(xy[0])), static_cast<int>(std::floor(xy[1])));
}

std::set<Rgb8> colours_in_rows(const travd::RgbImage& image, int y0, int y1) {
  std::set<Rgb8> colours;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < image.width_px; ++x) colours.insert(image.at(x, y));
  }
  return colours;
}

}  // namespace

TEST_CASE("the robot is a disc at its position with an arrow along its heading", "[io][map_picture]") {
  for (const double heading : {0.0, std::numbers::pi / 2, -2.5}) {
    MapPicture p = sample();
    p.robot = travd::PlanarPose{0.6, -0.4, heading};
    const travd::MapPictureLayout layout = travd::layout_map_picture(p);
    const travd::RgbImage image = travd::render_map_picture(p);
    REQUIRE(image.width_px == layout.width_px);
    REQUIRE(image.height_px == layout.height_px);
    CHECK(layout.pixels_per_cell == 8);
    const auto centre = layout.pixel_of(0.6, -0.4);
    // (0.6 - -1) / 0.05 = 32 cells from the left; (-0.4 - -2) / 0.05 = 32
    // cells up from the bottom, i.e. 28 cells from the top.
    CHECK(centre[0] == Approx(32 * 8));
    CHECK(centre[1] == Approx(28 * 8));
    const double length = layout.arrow_length_px;
    const double dx = std::cos(heading), dy = -std::sin(heading);  // image y points down
    INFO("heading " << heading << " rad, arrow " << length << " px");
    CHECK(at(image, centre) == travd::kRobotRgb);
    // Just inside the tip, and half way along the head.
    CHECK(at(image, {centre[0] + (length - 3) * dx, centre[1] + (length - 3) * dy}) == travd::kRobotRgb);
    CHECK(at(image, {centre[0] + 0.7 * length * dx, centre[1] + 0.7 * length * dy}) == travd::kRobotRgb);
    // Beyond the tip and behind the robot: the map shows.
    CHECK(at(image, {centre[0] + (length + 3) * dx, centre[1] + (length + 3) * dy}) == travd::kTraversableRgb);
    CHECK(at(image, {centre[0] - 0.8 * length * dx, centre[1] - 0.8 * length * dy}) == travd::kTraversableRgb);
  }
}

TEST_CASE("the path is a line through the past positions, under the robot", "[io][map_picture]") {
  MapPicture p = sample();
  p.path_m = {{-0.5, -1.5}, {0.5, -1.5}, {0.5, 0.5}};
  const travd::MapPictureLayout layout = travd::layout_map_picture(p);
  const travd::RgbImage image = travd::render_map_picture(p);
  CHECK(at(image, layout.pixel_of(0.0, -1.5)) == travd::kPathRgb);
  CHECK(at(image, layout.pixel_of(0.5, -0.5)) == travd::kPathRgb);
  CHECK(at(image, layout.pixel_of(0.0, -0.5)) == travd::kTraversableRgb);  // inside the corner: no line
  // A non-finite point breaks the line instead of drawing to infinity.
  p.path_m = {{-0.5, -1.5}, {NAN, 0.0}, {0.5, 0.5}};
  const travd::RgbImage broken = travd::render_map_picture(p);
  CHECK(at(broken, layout.pixel_of(0.0, -0.5)) == travd::kTraversableRgb);
}

TEST_CASE("the legend shows every cell colour, the scale bar is 1 m long", "[io][map_picture]") {
  MapPicture p = sample();
  p.robot = travd::PlanarPose{0.0, 0.0, 0.0};
  const travd::MapPictureLayout layout = travd::layout_map_picture(p);
  const travd::RgbImage image = travd::render_map_picture(p);
  REQUIRE(layout.legend_y_px == 60 * 8);
  REQUIRE(image.height_px > layout.legend_y_px + travd::kGlyphHeightPx);
  const std::set<Rgb8> legend = colours_in_rows(image, layout.legend_y_px, image.height_px);
  for (const Rgb8& colour : {travd::kTraversableRgb, travd::kNonTraversableRgb, travd::kUnknownRgb,
                             travd::kUnobservedRgb, travd::kRobotRgb, travd::kLegendTextRgb, travd::kLegendRgb}) {
    CHECK(legend.count(colour) == 1);
  }
  CHECK(legend.count(travd::kPathRgb) == 0);  // no path given: no path swatch
  // 1 m at 5 cm cells of 8 px.
  CHECK(layout.scale_bar_m == 1.0);
  CHECK(layout.scale_bar_px == 160);
  // The bar's horizontal stroke is 160 text-coloured pixels in one row.
  int longest_run = 0;
  for (int y = layout.legend_y_px; y < image.height_px; ++y) {
    int run = 0;
    for (int x = 0; x < image.width_px; ++x) {
      run = image.at(x, y) == travd::kLegendTextRgb ? run + 1 : 0;
      longest_run = std::max(longest_run, run);
    }
  }
  CHECK(longest_run == 160);
}

TEST_CASE("the degraded banner is there only when the map is degraded", "[io][map_picture]") {
  MapPicture p = sample();
  const travd::MapPictureLayout plain_layout = travd::layout_map_picture(p);
  const travd::RgbImage plain = travd::render_map_picture(p);
  CHECK(plain_layout.banner_height_px == 0);
  CHECK(colours_in_rows(plain, 0, plain.height_px).count(travd::kBannerRgb) == 0);

  p.degraded_reasons = {"input_stale", "overrun"};
  const travd::MapPictureLayout layout = travd::layout_map_picture(p);
  const travd::RgbImage image = travd::render_map_picture(p);
  REQUIRE(layout.banner_height_px > travd::kGlyphHeightPx);
  CHECK(layout.map_y_px == layout.banner_height_px);
  CHECK(image.height_px == plain.height_px + layout.banner_height_px);
  const std::set<Rgb8> banner = colours_in_rows(image, 0, layout.banner_height_px);
  CHECK(banner == std::set<Rgb8>{travd::kBannerRgb, travd::kBannerTextRgb});  // text on the banner
  // The cells moved down by the banner, unchanged.
  CHECK(image.at(0, layout.map_y_px) == travd::kTraversableRgb);
  CHECK(image.at(90 * 8, layout.map_y_px) == travd::kNonTraversableRgb);
}

TEST_CASE("a tiny map still gets a readable legend; bad input is refused", "[io][map_picture]") {
  MapPicture p;
  p.width_cells = 2;
  p.height_cells = 1;
  p.states = {0, 3};
  const travd::MapPictureLayout layout = travd::layout_map_picture(p);
  CHECK(layout.width_px >= travd::text_width_px("non-traversable", 1));
  CHECK(layout.scale_bar_m == Approx(0.2));  // 1 m would be 200 px beside a 16 px map
  p.states = {0};
  CHECK_THROWS_AS(travd::layout_map_picture(p), std::invalid_argument);
}

TEST_CASE("the bitmap font: upper case for lower, '?' for the unknown, 6 px advance", "[io][bitmap_font]") {
  CHECK(travd::glyph_rows('a') == travd::glyph_rows('A'));
  CHECK(travd::glyph_rows('~') == travd::glyph_rows('?'));
  CHECK(travd::glyph_rows('I') != travd::glyph_rows('1'));
  CHECK(travd::glyph_rows(' ') == std::array<std::uint8_t, 7>{});
  CHECK(travd::text_width_px("", 2) == 0);
  CHECK(travd::text_width_px("AB", 1) == 11);
  CHECK(travd::text_width_px("AB", 2) == 22);
  // Every glyph the pictures use is drawn, and differs from '?'.
  for (const char c : std::string("abcdefghijklmnopqrstuvwxyz0123456789.,:;-_/()%+=<>")) {
    INFO(c);
    CHECK(travd::glyph_rows(c) != travd::glyph_rows('?'));
  }
  // 'T' at scale 2: the top bar is 10 px wide, the stem 2 px.
  travd::RgbImage image(12, 16, {0, 0, 0});
  travd::draw_text(image.rgb.data(), 12, 16, 0, 0, "T", 2, {255, 255, 255});
  int top = 0, stem = 0;
  for (int x = 0; x < 12; ++x) {
    top += image.at(x, 0)[0] == 255;
    stem += image.at(x, 10)[0] == 255;
  }
  CHECK(top == 10);
  CHECK(stem == 2);
}
