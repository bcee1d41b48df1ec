#include "io/png.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

namespace travd {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through a callback; we keep the message and longjmp
// back to the setjmp in the caller, which turns it into an InputError.
struct ErrorState {
  char message[256] = "unknown libpng error";
};

void on_error(png_structp png, png_const_charp msg) {
  auto* state = static_cast<ErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof state->message, "%s", msg);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

File open_or_throw(const std::string& path, const char* mode) {
  File f(std::fopen(path.c_str(), mode));
  if (!f) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  return f;
}

void write_png(const std::string& path, int width, int height, int color_type, int bit_depth,
               const std::uint8_t* data, std::size_t row_bytes) {
  if (width <= 0 || height <= 0) throw InputError(path, "refusing to write an empty image");
  File f = open_or_throw(path, "wb");
  ErrorState state;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
  if (!png) throw InputError(path, "libpng: out of memory");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw InputError(path, "libpng: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw InputError(path, std::string("cannot write PNG: ") + state.message);
  }
  png_init_io(png, f.get());
  png_set_compression_level(png, 1);  // depth frames are written often; speed beats size
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth,
               color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);  // PNG is big-endian; our buffer is host (little) order
  for (int y = 0; y < height; ++y) {
    png_write_row(png, const_cast<png_bytep>(data + static_cast<std::size_t>(y) * row_bytes));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(f.get()) != 0) throw InputError(path, std::string("cannot write: ") + std::strerror(errno));
}

}  // namespace

void read_png_gray16(const std::string& path, Gray16Image& out) {
  File f = open_or_throw(path, "rb");
  png_byte signature[8];
  if (std::fread(signature, 1, sizeof signature, f.get()) != sizeof signature ||
      png_sig_cmp(signature, 0, sizeof signature) != 0) {
    throw InputError(path, "not a PNG file");
  }
  ErrorState state;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
  if (!png) throw InputError(path, "libpng: out of memory");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw InputError(path, "libpng: out of memory");
  }
  // Anything thrown past setjmp would skip libpng's cleanup, so failures are
  // recorded here and thrown after png_destroy_read_struct.
  std::string failure;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(path, std::string("corrupt PNG: ") + state.message);
  }
  png_init_io(png, f.get());
  png_set_sig_bytes(png, sizeof signature);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  const int color_type = png_get_color_type(png, info);
  if (color_type != PNG_COLOR_TYPE_GRAY || bit_depth != 16) {
    failure = "expected a 16-bit greyscale depth PNG, found " + std::to_string(bit_depth) + "-bit " +
              (color_type == PNG_COLOR_TYPE_GRAY ? std::string("greyscale") : std::string("colour"));
  } else if (width == 0 || height == 0 || width > 8192 || height > 8192) {
    failure = "implausible size " + std::to_string(width) + "x" + std::to_string(height);
  } else {
    png_set_swap(png);
    // An Adam7-interlaced file comes as 7 passes over the rows; without this
    // libpng hands out the passes' sub-images as if they were the rows.
    const int passes = png_set_interlace_handling(png);
    out.width_px = static_cast<int>(width);
    out.height_px = static_cast<int>(height);
    out.pixels.resize(static_cast<std::size_t>(width) * height);
    for (int pass = 0; pass < passes; ++pass) {
      for (png_uint_32 y = 0; y < height; ++y) {
        png_read_row(png, reinterpret_cast<png_bytep>(out.pixels.data() + static_cast<std::size_t>(y) * width),
                     nullptr);
      }
    }
    png_read_end(png, nullptr);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!failure.empty()) throw InputError(path, failure);
}

Gray16Image read_png_gray16(const std::string& path) {
  Gray16Image image;
  read_png_gray16(path, image);
  return image;
}

void write_png_gray16(const std::string& path, int width_px, int height_px, const std::uint16_t* pixels) {
  write_png(path, width_px, height_px, PNG_COLOR_TYPE_GRAY, 16, reinterpret_cast<const std::uint8_t*>(pixels),
            static_cast<std::size_t>(width_px) * 2);
}

void write_png_gray8(const std::string& path, int width_px, int height_px, const std::uint8_t* pixels) {
  write_png(path, width_px, height_px, PNG_COLOR_TYPE_GRAY, 8, pixels, static_cast<std::size_t>(width_px));
}

void write_png_rgb8(const std::string& path, int width_px, int height_px, const std::uint8_t* rgb) {
  write_png(path, width_px, height_px, PNG_COLOR_TYPE_RGB, 8, rgb, static_cast<std::size_t>(width_px) * 3);
}

}  // namespace travd
