// Reads a PNG as 8-bit RGB for tests that check pictures pixel by pixel
// (libpng's simplified API); a file libpng cannot read fails the test.
#pragma once

#include <png.h>

#include <catch2/catch.hpp>
#include <filesystem>

#include "io/raster_draw.hpp"

namespace travd::test {

inline RgbImage read_rgb_png(const std::filesystem::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  REQUIRE(png_image_begin_read_from_file(&image, path.c_str()) != 0);
  image.format = PNG_FORMAT_RGB;
  RgbImage out;
  out.width_px = static_cast<int>(image.width);
  out.height_px = static_cast<int>(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  REQUIRE(png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) != 0);
  return out;
}

}  // namespace travd::test
