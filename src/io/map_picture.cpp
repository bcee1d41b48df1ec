#include "io/map_picture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string_view>

#include "io/bitmap_font.hpp"
#include "io/map_files.hpp"

namespace travd {
namespace {

constexpr int kPadPx = 4;

struct LegendItem {
  std::string text;
  Rgb8 swatch;
  int bar_px = 0;  // > 0: a scale bar of this length instead of a swatch
};

std::vector<LegendItem> legend_items(const MapPicture& picture, const MapPictureLayout& layout) {
  std::vector<LegendItem> items{{"traversable", kTraversableRgb},
                                {"non-traversable", kNonTraversableRgb},
                                {"unknown", kUnknownRgb},
                                {"unobserved", kUnobservedRgb}};
  if (picture.robot) items.push_back({"robot", kRobotRgb});
  if (!picture.path_m.empty()) items.push_back({"path", kPathRgb});
  char text[16];
  if (layout.scale_bar_m >= 1.0) {
    std::snprintf(text, sizeof text, "%.0f m", layout.scale_bar_m);
  } else {
    std::snprintf(text, sizeof text, "%.0f cm", layout.scale_bar_m * 100.0);
  }
  items.push_back({text, kLegendTextRgb, layout.scale_bar_px});
  return items;
}

int item_width_px(const LegendItem& item, int scale) {
  const int mark = item.bar_px > 0 ? item.bar_px : kGlyphHeightPx * scale;
  return mark + 2 * scale + text_width_px(item.text, scale);
}

// Lays out (and with image, draws) the legend from y; returns its height.
int flow_legend(const std::vector<LegendItem>& items, int width_px, int y, int scale, RgbImage* image) {
  const int line_px = kLineAdvancePx * scale + kPadPx;
  int x = kPadPx, line_y = y + kPadPx;
  for (const LegendItem& item : items) {
    const int w = item_width_px(item, scale);
    if (x > kPadPx && x + w > width_px - kPadPx) {
      x = kPadPx;
      line_y += line_px;
    }
    if (image != nullptr) {
      const int glyph_h = kGlyphHeightPx * scale;
      if (item.bar_px > 0) {
        // The bar with end ticks, its length the stated distance.
        fill_rect(*image, x, line_y + glyph_h - 2 * scale, item.bar_px, 2 * scale, item.swatch);
        fill_rect(*image, x, line_y, scale, glyph_h, item.swatch);
        fill_rect(*image, x + item.bar_px - scale, line_y, scale, glyph_h, item.swatch);
      } else {
        fill_rect(*image, x, line_y, glyph_h, glyph_h, item.swatch);
      }
      const int text_x = x + (item.bar_px > 0 ? item.bar_px : glyph_h) + 2 * scale;
      draw_text(image->rgb.data(), image->width_px, image->height_px, text_x, line_y, item.text, scale, kLegendTextRgb);
    }
    x += w + 4 * scale;
  }
  return line_y + line_px - y;
}

std::string banner_text(const std::vector<std::string>& reasons) {
  std::string text = "degraded:";
  for (std::size_t i = 0; i < reasons.size(); ++i) text += (i == 0 ? " " : ", ") + reasons[i];
  return text;
}

CellState state_at(const MapPicture& picture, int column, int row_from_top) {
  const int row = picture.top_row_first ? row_from_top : picture.height_cells - 1 - row_from_top;
  const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(picture.width_cells) +
                        static_cast<std::size_t>(column);
  const std::uint8_t s = picture.states[i];
  return s <= static_cast<std::uint8_t>(CellState::kNonTraversable) ? static_cast<CellState>(s) : CellState::kUnknown;
}

}  // namespace

Rgb8 cell_rgb(CellState state) noexcept {
  switch (state) {
    case CellState::kTraversable: return kTraversableRgb;
    case CellState::kNonTraversable: return kNonTraversableRgb;
    case CellState::kUnobserved: return kUnobservedRgb;
    case CellState::kUnknown: break;
  }
  return kUnknownRgb;
}

std::array<double, 2> MapPictureLayout::pixel_of(double x_m, double y_m) const {
  return {map_x_px + (x_m - origin_x_m) / cell_m * pixels_per_cell,
          map_y_px + (height_cells - (y_m - origin_y_m) / cell_m) * pixels_per_cell};
}

MapPictureLayout layout_map_picture(const MapPicture& p) {
  if (p.width_cells <= 0 || p.height_cells <= 0 || !(p.cell_m > 0.0) ||
      p.states.size() != static_cast<std::size_t>(p.width_cells) * static_cast<std::size_t>(p.height_cells)) {
    throw std::invalid_argument("map picture: " + std::to_string(p.states.size()) + " states for " +
                                std::to_string(p.width_cells) + " x " + std::to_string(p.height_cells) + " cells");
  }
  MapPictureLayout l;
  l.pixels_per_cell = p.pixels_per_cell > 0 ? p.pixels_per_cell : map_png_pixels_per_cell(p.width_cells, p.height_cells);
  l.cell_m = p.cell_m;
  l.origin_x_m = p.origin_x_m;
  l.origin_y_m = p.origin_y_m;
  l.height_cells = p.height_cells;
  const int map_w = p.width_cells * l.pixels_per_cell;
  const int map_h = p.height_cells * l.pixels_per_cell;
  l.text_scale = map_w >= 480 ? 2 : 1;
  l.banner_height_px = p.degraded_reasons.empty() ? 0 : kLineAdvancePx * l.text_scale + 2 * kPadPx;
  l.map_y_px = l.banner_height_px;
  l.legend_y_px = l.map_y_px + map_h;
  l.arrow_length_px = std::clamp(std::min(map_w, map_h) / 12.0, 12.0, 60.0);
  // 1 m, unless that is longer than half the map (then the longest of 50,
  // 20, 10 cm that fits) or too short to see (then 2 m or 5 m).
  const double px_per_m = l.pixels_per_cell / p.cell_m;
  const double longest_px = std::max(map_w / 2.0, 40.0);
  constexpr double kShortestPx = 30.0;
  l.scale_bar_m = 1.0;
  if (px_per_m > longest_px) {
    l.scale_bar_m = 0.1;
    for (const double metres : {0.5, 0.2}) {
      if (metres * px_per_m <= longest_px) {
        l.scale_bar_m = metres;
        break;
      }
    }
  } else if (px_per_m < kShortestPx) {
    l.scale_bar_m = 2.0 * px_per_m >= kShortestPx ? 2.0 : 5.0;
  }
  l.scale_bar_px = std::max(1, static_cast<int>(std::lround(l.scale_bar_m * px_per_m)));
  int widest = 0;
  for (const LegendItem& item : legend_items(p, l)) widest = std::max(widest, item_width_px(item, l.text_scale));
  l.width_px = std::max(map_w, widest + 2 * kPadPx);
  l.height_px = l.legend_y_px + flow_legend(legend_items(p, l), l.width_px, l.legend_y_px, l.text_scale, nullptr);
  return l;
}

RgbImage render_map_picture(const MapPicture& p) {
  const MapPictureLayout l = layout_map_picture(p);
  RgbImage image(l.width_px, l.height_px, kLegendRgb);
  if (l.banner_height_px > 0) {
    fill_rect(image, 0, 0, l.width_px, l.banner_height_px, kBannerRgb);
    draw_text(image.rgb.data(), image.width_px, image.height_px, kPadPx, kPadPx + l.text_scale / 2,
              banner_text(p.degraded_reasons), l.text_scale, kBannerTextRgb);
  }
  const int ppc = l.pixels_per_cell;
  for (int row = 0; row < p.height_cells; ++row) {
    for (int column = 0; column < p.width_cells; ++column) {
      fill_rect(image, l.map_x_px + column * ppc, l.map_y_px + row * ppc, ppc, ppc, cell_rgb(state_at(p, column, row)));
    }
  }
  // Path and robot are clipped to the map area: drawn into a copy of it.
  RgbImage map_area(p.width_cells * ppc, p.height_cells * ppc, kUnobservedRgb);
  for (int y = 0; y < map_area.height_px; ++y) {
    for (int x = 0; x < map_area.width_px; ++x) map_area.set(x, y, image.at(l.map_x_px + x, l.map_y_px + y));
  }
  MapPictureLayout local = l;
  local.map_x_px = 0;
  local.map_y_px = 0;
  const double thickness = l.text_scale;
  for (std::size_t i = 1; i < p.path_m.size(); ++i) {
    const auto& a = p.path_m[i - 1];
    const auto& b = p.path_m[i];
    if (!std::isfinite(a[0] + a[1] + b[0] + b[1])) continue;
    const auto pa = local.pixel_of(a[0], a[1]);
    const auto pb = local.pixel_of(b[0], b[1]);
    draw_line(map_area, pa[0], pa[1], pb[0], pb[1], thickness, kPathRgb);
  }
  if (p.robot && std::isfinite(p.robot->x_m + p.robot->y_m + p.robot->heading_rad)) {
    const auto c = local.pixel_of(p.robot->x_m, p.robot->y_m);
    const double length = l.arrow_length_px;
    // Image y points down: the heading's +y is -y in the picture.
    const double dx = std::cos(p.robot->heading_rad), dy = -std::sin(p.robot->heading_rad);
    const std::array<double, 2> tip{c[0] + length * dx, c[1] + length * dy};
    const std::array<double, 2> base{c[0] + 0.45 * length * dx, c[1] + 0.45 * length * dy};
    const double half_width = 0.3 * length;
    fill_disc(map_area, c[0], c[1], std::max(2.0, length / 5.0), kRobotRgb);
    draw_line(map_area, c[0], c[1], base[0], base[1], std::max(2.0, length / 8.0), kRobotRgb);
    fill_triangle(map_area, tip, {base[0] - half_width * dy, base[1] + half_width * dx},
                  {base[0] + half_width * dy, base[1] - half_width * dx}, kRobotRgb);
  }
  blit(image, map_area, l.map_x_px, l.map_y_px);
  flow_legend(legend_items(p, l), l.width_px, l.legend_y_px, l.text_scale, &image);
  return image;
}

}  // namespace travd
