// An RGB image and the few drawing primitives travd's pictures need: filled
// rectangles, thick lines, filled triangles and discs, and copying one image
// into another.
//
// Contract: coordinates are pixels, x right, y down, (0, 0) the top-left
// pixel's corner; a pixel is inked when its centre lies inside the shape
// (lines: within half the thickness of the segment). Everything clips at the
// image border, so shapes may lie partly or wholly outside. Pure.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace travd {

using Rgb8 = std::array<std::uint8_t, 3>;

struct RgbImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> rgb;  // 3 bytes per pixel, row-major, row 0 = top

  RgbImage() = default;
  RgbImage(int width, int height, const Rgb8& fill);
  [[nodiscard]] Rgb8 at(int x, int y) const;
  void set(int x, int y, const Rgb8& colour);  // ignored outside the image
};

void fill_rect(RgbImage& image, int x, int y, int width, int height, const Rgb8& colour);
void draw_line(RgbImage& image, double x0, double y0, double x1, double y1, double thickness, const Rgb8& colour);
void fill_triangle(RgbImage& image, const std::array<double, 2>& a, const std::array<double, 2>& b,
                   const std::array<double, 2>& c, const Rgb8& colour);
void fill_disc(RgbImage& image, double cx, double cy, double radius, const Rgb8& colour);
// Copies source with its top-left corner at (x, y) of target.
void blit(RgbImage& target, const RgbImage& source, int x, int y);

}  // namespace travd
