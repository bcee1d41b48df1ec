// PNG reading and writing through libpng: 16-bit grey depth images in, 8-bit
// grey / RGB images out.
//
// Contract: every failure (missing file, not a PNG, wrong bit depth or colour
// type, truncated data) throws InputError naming the file. Never aborts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace travd {

struct Gray16Image {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint16_t> pixels;  // row-major
};

// Reads a 16-bit single-channel PNG. 8-bit or colour PNGs are refused: a depth
// image that lost its bit depth is corrupt, not something to guess at.
Gray16Image read_png_gray16(const std::string& path);
// Same, into a caller-owned image whose buffer is reused when the size matches.
void read_png_gray16(const std::string& path, Gray16Image& out);

void write_png_gray16(const std::string& path, int width_px, int height_px, const std::uint16_t* pixels);
void write_png_gray8(const std::string& path, int width_px, int height_px, const std::uint8_t* pixels);
// rgb: 3 bytes per pixel, row-major.
void write_png_rgb8(const std::string& path, int width_px, int height_px, const std::uint8_t* rgb);

}  // namespace travd
