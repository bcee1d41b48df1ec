// io/png: the depth PNG reader on files other writers produce (regressions
// from tests/fuzz, see README "Fuzzing").
#include <catch2/catch.hpp>

#include <png.h>

#include <cstdio>
#include <vector>

#include "io/png.hpp"
#include "test_files.hpp"

namespace {

// Writes a 16-bit grey PNG with libpng directly, Adam7-interlaced as some
// tools (ImageMagick -interlace PNG, GIMP's "interlacing" box) save them.
void write_interlaced_gray16(const std::string& path, int width, int height, const std::vector<std::uint16_t>& pixels) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  REQUIRE(file != nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  REQUIRE(setjmp(png_jmpbuf(png)) == 0);
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 16, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_ADAM7, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_swap(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    rows[static_cast<std::size_t>(y)] = reinterpret_cast<png_bytep>(
        const_cast<std::uint16_t*>(pixels.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width)));
  }
  png_set_interlace_handling(png);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(file);
}

}  // namespace

TEST_CASE("an Adam7-interlaced depth PNG reads as the image it holds", "[unit]") {
  // Found writing fuzz_png: rows were read without libpng's interlace handling,
  // so an interlaced file came back as its first passes' pixels, silently.
  const travd::test::TempDir dir;
  const int width = 13, height = 9;  // not multiples of 8: every pass is partial
  std::vector<std::uint16_t> pixels(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint16_t>(1000 + 37 * i);
  const std::string path = dir.file("interlaced.png");
  write_interlaced_gray16(path, width, height, pixels);

  const travd::Gray16Image image = travd::read_png_gray16(path);
  CHECK(image.width_px == width);
  CHECK(image.height_px == height);
  CHECK(image.pixels == pixels);

  travd::Gray16Image reused;
  travd::read_png_gray16(path, reused);
  travd::read_png_gray16(path, reused);  // the buffer-reusing form, twice (rows are filled pass by pass)
  CHECK(reused.pixels == pixels);
}

TEST_CASE("a depth PNG written by travd reads back exactly", "[unit]") {
  const travd::test::TempDir dir;
  const std::vector<std::uint16_t> pixels{0, 1, 65535, 5000, 12345, 42};
  travd::write_png_gray16(dir.file("d.png"), 3, 2, pixels.data());
  const travd::Gray16Image image = travd::read_png_gray16(dir.file("d.png"));
  CHECK(image.width_px == 3);
  CHECK(image.height_px == 2);
  CHECK(image.pixels == pixels);
}
