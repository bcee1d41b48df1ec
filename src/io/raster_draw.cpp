#include "io/raster_draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace travd {
namespace {

struct Box {
  int x0, y0, x1, y1;  // [x0, x1) x [y0, y1), clipped
};

Box clipped_box(const RgbImage& image, double min_x, double min_y, double max_x, double max_y) {
  return {std::max(0, static_cast<int>(std::floor(min_x))), std::max(0, static_cast<int>(std::floor(min_y))),
          std::min(image.width_px, static_cast<int>(std::ceil(max_x)) + 1),
          std::min(image.height_px, static_cast<int>(std::ceil(max_y)) + 1)};
}

double cross(const std::array<double, 2>& o, const std::array<double, 2>& a, double px, double py) {
  return (a[0] - o[0]) * (py - o[1]) - (a[1] - o[1]) * (px - o[0]);
}

}  // namespace

RgbImage::RgbImage(int width, int height, const Rgb8& fill) : width_px(width), height_px(height) {
  rgb.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) std::copy(fill.begin(), fill.end(), rgb.begin() + static_cast<std::ptrdiff_t>(i));
}

Rgb8 RgbImage::at(int x, int y) const {
  const std::size_t i = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) + static_cast<std::size_t>(x));
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void RgbImage::set(int x, int y, const Rgb8& colour) {
  if (x < 0 || y < 0 || x >= width_px || y >= height_px) return;
  const std::size_t i = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) + static_cast<std::size_t>(x));
  std::copy(colour.begin(), colour.end(), rgb.begin() + static_cast<std::ptrdiff_t>(i));
}

void fill_rect(RgbImage& image, int x, int y, int width, int height, const Rgb8& colour) {
  for (int py = std::max(0, y); py < std::min(image.height_px, y + height); ++py) {
    for (int px = std::max(0, x); px < std::min(image.width_px, x + width); ++px) image.set(px, py, colour);
  }
}

void draw_line(RgbImage& image, double x0, double y0, double x1, double y1, double thickness, const Rgb8& colour) {
  const double half = std::max(0.5, thickness / 2.0);
  const Box box = clipped_box(image, std::min(x0, x1) - half, std::min(y0, y1) - half, std::max(x0, x1) + half,
                              std::max(y0, y1) + half);
  const double dx = x1 - x0, dy = y1 - y0;
  const double length2 = dx * dx + dy * dy;
  for (int py = box.y0; py < box.y1; ++py) {
    for (int px = box.x0; px < box.x1; ++px) {
      const double cx = px + 0.5, cy = py + 0.5;
      // Distance from the pixel centre to the segment.
      const double t = length2 > 0.0 ? std::clamp(((cx - x0) * dx + (cy - y0) * dy) / length2, 0.0, 1.0) : 0.0;
      const double ex = cx - (x0 + t * dx), ey = cy - (y0 + t * dy);
      if (ex * ex + ey * ey <= half * half) image.set(px, py, colour);
    }
  }
}

void fill_triangle(RgbImage& image, const std::array<double, 2>& a, const std::array<double, 2>& b,
                   const std::array<double, 2>& c, const Rgb8& colour) {
  const Box box = clipped_box(image, std::min({a[0], b[0], c[0]}), std::min({a[1], b[1], c[1]}),
                              std::max({a[0], b[0], c[0]}), std::max({a[1], b[1], c[1]}));
  for (int py = box.y0; py < box.y1; ++py) {
    for (int px = box.x0; px < box.x1; ++px) {
      const double cx = px + 0.5, cy = py + 0.5;
      const double d0 = cross(a, b, cx, cy), d1 = cross(b, c, cx, cy), d2 = cross(c, a, cx, cy);
      const bool negative = d0 < 0 || d1 < 0 || d2 < 0;
      const bool positive = d0 > 0 || d1 > 0 || d2 > 0;
      if (!(negative && positive)) image.set(px, py, colour);
    }
  }
}

void fill_disc(RgbImage& image, double cx, double cy, double radius, const Rgb8& colour) {
  const Box box = clipped_box(image, cx - radius, cy - radius, cx + radius, cy + radius);
  for (int py = box.y0; py < box.y1; ++py) {
    for (int px = box.x0; px < box.x1; ++px) {
      const double ex = px + 0.5 - cx, ey = py + 0.5 - cy;
      if (ex * ex + ey * ey <= radius * radius) image.set(px, py, colour);
    }
  }
}

void blit(RgbImage& target, const RgbImage& source, int x, int y) {
  for (int py = 0; py < source.height_px; ++py) {
    for (int px = 0; px < source.width_px; ++px) target.set(x + px, y + py, source.at(px, py));
  }
}

}  // namespace travd
