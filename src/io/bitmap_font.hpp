// A tiny built-in 5x7 bitmap font for the labels drawn into travd's pictures
// (map.png, `travctl snapshot`, `travd replay --frames-out`): the legend, the
// scale bar and the degraded banner. No font file, no dependency.
//
// Contract: only the glyphs those labels need: A-Z (lower case is drawn as
// upper case), 0-9, space and . , : ; - _ / ( ) % + = < > ? ; any other
// character is drawn as '?'. Each glyph is 5 x 7 pixels on a 6 x 8 advance
// (one column and one row of spacing), scaled by a whole factor. Drawing
// clips at the image border. Pure; allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace travd {

inline constexpr int kGlyphWidthPx = 5;
inline constexpr int kGlyphHeightPx = 7;
inline constexpr int kGlyphAdvancePx = 6;   // per character, at scale 1
inline constexpr int kLineAdvancePx = 8;

// Row r (0 = top) of the glyph for c: bit 4 is the leftmost pixel.
[[nodiscard]] std::array<std::uint8_t, kGlyphHeightPx> glyph_rows(char c) noexcept;

// Width in pixels of text drawn at scale (no trailing spacing column).
[[nodiscard]] int text_width_px(std::string_view text, int scale) noexcept;

// Draws text with its top-left corner at (x, y) into an RGB image of
// width_px x height_px (3 bytes per pixel, row-major), in colour.
void draw_text(std::uint8_t* rgb, int width_px, int height_px, int x, int y, std::string_view text, int scale,
               const std::array<std::uint8_t, 3>& colour) noexcept;

}  // namespace travd
