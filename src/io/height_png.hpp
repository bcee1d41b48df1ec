// The fused height layer as a picture: map_height.png beside map.png.
//
// Purpose: a person checks the heights the height rules compare (where the
// table top is, that the floor is flat) at a glance. Each cell with a fused
// height is coloured on a ramp from the lowest (dark blue) through cyan,
// green and yellow to the highest (red) height in the raster; cells without
// one are dark grey. The ramp's ends are the raster's own extremes, so the
// picture has no legend: the replay's summary line prints them.
//
// Contract: uses MapRaster::height_m (rasterize() fills it) and the same
// pixels per cell as map.png (map_png_pixels_per_cell), so the two overlay.
// Throws InputError naming the file on a write failure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/map_files.hpp"

namespace travd {

struct HeightRange {
  float lowest_m = 0.0f, highest_m = 0.0f;
  bool empty = true;  // no cell has a height
};

[[nodiscard]] HeightRange height_range(const MapRaster& raster);

// RGB of one height on the ramp over range (lowest -> blue, highest -> red).
void height_colour(float height_m, const HeightRange& range, std::uint8_t rgb[3]);

// Writes the picture of raster's heights to path (a PNG); returns the range used.
HeightRange write_height_png(const MapRaster& raster, const std::string& path);

}  // namespace travd
