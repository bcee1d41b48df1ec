#include "fuse/map_cell.hpp"

#include <algorithm>
#include <cmath>

namespace travd {

void add_height_sample(MapCell& cell, float z_m) {
  if (cell.height_samples == 0) {
    cell.height_m = z_m;
    cell.spread_mm = 0;
    cell.height_samples = 1;
    return;
  }
  const float n = static_cast<float>(std::min<std::uint8_t>(cell.height_samples, kHeightWindow - 1));
  const float weight = 1.0f / (n + 1.0f);
  const float spread_m = static_cast<float>(cell.spread_mm) * 1e-3f;
  const float clip = std::max(3.0f * spread_m, kHeightClipFloorM);
  const float r = std::clamp(z_m - cell.height_m, -clip, clip);
  cell.height_m += weight * r;
  const float spread = spread_m + weight * (std::fabs(r) - spread_m);
  cell.spread_mm = static_cast<std::uint16_t>(std::min(65535.0f, spread * 1e3f + 0.5f));
  if (cell.height_samples < 255) ++cell.height_samples;
}

}  // namespace travd
