#include "io/height_png.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "io/png.hpp"

namespace travd {
namespace {

// The ramp's stops, evenly spaced from lowest to highest.
constexpr std::array<std::array<float, 3>, 5> kStops = {{
    {20, 30, 140},   // dark blue
    {0, 190, 230},   // cyan
    {40, 190, 60},   // green
    {240, 220, 40},  // yellow
    {220, 30, 30},   // red
}};
constexpr std::uint8_t kNoHeightGrey = 40;

}  // namespace

HeightRange height_range(const MapRaster& raster) {
  HeightRange range;
  for (const float h : raster.height_m) {
    if (std::isnan(h)) continue;
    if (range.empty) {
      range = HeightRange{h, h, false};
    } else {
      range.lowest_m = std::min(range.lowest_m, h);
      range.highest_m = std::max(range.highest_m, h);
    }
  }
  return range;
}

void height_colour(float height_m, const HeightRange& range, std::uint8_t rgb[3]) {
  const float span = range.highest_m - range.lowest_m;
  const float t = span > 0.0f ? std::clamp((height_m - range.lowest_m) / span, 0.0f, 1.0f) : 0.5f;
  const float x = t * static_cast<float>(kStops.size() - 1);
  const auto k = std::min(static_cast<std::size_t>(x), kStops.size() - 2);
  const float f = x - static_cast<float>(k);
  for (int i = 0; i < 3; ++i) {
    rgb[i] = static_cast<std::uint8_t>(std::lround(kStops[k][i] + f * (kStops[k + 1][i] - kStops[k][i])));
  }
}

HeightRange write_height_png(const MapRaster& raster, const std::string& path) {
  if (raster.height_m.size() != raster.cells.size()) {
    throw std::invalid_argument("write_height_png: the raster has no heights (rasterize() fills them)");
  }
  const HeightRange range = height_range(raster);
  const int scale = map_png_pixels_per_cell(raster.width_px, raster.height_px);
  const int width = raster.width_px * scale, height = raster.height_px * scale;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (int row = 0; row < height; ++row) {
    for (int column = 0; column < width; ++column) {
      const float h = raster.height_m[raster.index(column / scale, row / scale)];
      std::uint8_t* px = &rgb[3 * (static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                                   static_cast<std::size_t>(column))];
      if (std::isnan(h)) {
        px[0] = px[1] = px[2] = kNoHeightGrey;
      } else {
        height_colour(h, range, px);
      }
    }
  }
  write_png_rgb8(path, width, height, rgb.data());
  return range;
}

}  // namespace travd
