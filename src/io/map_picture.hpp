// The map as a picture for people: map.png (`travd replay`), `travctl
// snapshot` and each frame of `travd replay --frames-out` are drawn here, so
// they look alike and use one set of colours.
//
// What is drawn, top to bottom:
//  - a banner naming the degraded reasons, only when there are any (orange,
//    "DEGRADED: INPUT_STALE, OVERRUN");
//  - the cells, each a square of pixels_per_cell pixels (nearest neighbour),
//    in the paper's Fig. 2 colours (green traversable, red non-traversable,
//    yellow unknown, dark grey never observed);
//  - over them the robot's recent path (a white line through its past
//    positions, oldest first) and the robot (a blue disc at its position and
//    an arrow along its heading);
//  - a legend strip: a swatch and name per cell colour (plus the robot and the
//    path when drawn) and a scale bar of a round length (1 m unless that does
//    not fit), wrapped over as many lines as the width needs.
// Text uses io/bitmap_font.hpp, at twice its size on pictures 480 px wide or
// more. The image is as wide as the map, or as the widest legend item.
//
// Contract: the map area's pixel (x, y) belongs to cell (x / ppc, y / ppc)
// counted from the top-left cell; layout_map_picture() says where everything
// lies, so callers (and tests) can find the robot's pixel. A robot or path
// point that is not finite is not drawn; points off the map are clipped.
// Sizes that are not positive or states of the wrong size throw
// std::invalid_argument. Pure (no I/O).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fuse/traversability_map.hpp"
#include "io/raster_draw.hpp"

namespace travd {

inline constexpr Rgb8 kTraversableRgb{40, 170, 40};
inline constexpr Rgb8 kNonTraversableRgb{210, 30, 30};
inline constexpr Rgb8 kUnknownRgb{235, 215, 40};
inline constexpr Rgb8 kUnobservedRgb{60, 60, 60};
inline constexpr Rgb8 kRobotRgb{40, 110, 255};
inline constexpr Rgb8 kPathRgb{255, 255, 255};
inline constexpr Rgb8 kBannerRgb{255, 140, 0};
inline constexpr Rgb8 kBannerTextRgb{0, 0, 0};
inline constexpr Rgb8 kLegendRgb{25, 25, 25};
inline constexpr Rgb8 kLegendTextRgb{235, 235, 235};

[[nodiscard]] Rgb8 cell_rgb(CellState state) noexcept;

// A pose in the map plane: heading in radians from +x towards +y.
struct PlanarPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
};

struct MapPicture {
  int width_cells = 0;
  int height_cells = 0;
  std::vector<std::uint8_t> states;  // static_cast<uint8_t>(CellState), width * height
  bool top_row_first = true;         // MapRaster order; false: row 0 is the lowest y (shm, snapshot)
  double cell_m = 0.04;
  double origin_x_m = 0.0;  // lower-left corner of the lower-left cell
  double origin_y_m = 0.0;
  std::optional<PlanarPose> robot;
  std::vector<std::array<double, 2>> path_m;  // x, y; oldest first
  std::vector<std::string> degraded_reasons;
  int pixels_per_cell = 0;  // 0: map_png_pixels_per_cell(width, height)
};

struct MapPictureLayout {
  int width_px = 0;
  int height_px = 0;
  int pixels_per_cell = 1;
  int text_scale = 1;
  int banner_height_px = 0;  // 0 without degraded reasons
  int map_x_px = 0;          // top-left corner of the cells
  int map_y_px = 0;
  int legend_y_px = 0;       // top of the legend strip
  double arrow_length_px = 0.0;
  double scale_bar_m = 1.0;
  int scale_bar_px = 0;
  double cell_m = 0.04, origin_x_m = 0.0, origin_y_m = 0.0;
  int height_cells = 0;

  // Image position (fractional pixels) of a map point.
  [[nodiscard]] std::array<double, 2> pixel_of(double x_m, double y_m) const;
};

[[nodiscard]] MapPictureLayout layout_map_picture(const MapPicture& picture);
[[nodiscard]] RgbImage render_map_picture(const MapPicture& picture);

}  // namespace travd
