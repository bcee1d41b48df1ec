// Fuzz target: the depth PNG reader (io/png: read_png_gray16, both the
// returning and the buffer-reusing form) over libpng, on arbitrary bytes
// written to a scratch file (the reader takes a path).
// Properties (the contract): every failure is an InputError, never an abort,
// a longjmp past C++ frames or an overrun; an image read has width x height
// pixels within the reader's 8192 x 8192 limit, and reading it again into a
// reused buffer gives the same pixels.
#include "core/error.hpp"
#include "fuzz_support.hpp"
#include "io/png.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  const std::string path = fuzz::scratch_dir() + "/in.png";
  fuzz::write_file(path, fuzz::as_text(data, size));
  static Gray16Image reused;  // keeps its buffer from input to input, as a replay loop does
  Gray16Image image;
  try {
    image = read_png_gray16(path);
  } catch (const InputError&) {
    try {
      read_png_gray16(path, reused);
    } catch (const InputError&) {
      return 0;
    }
    std::fprintf(stderr, "the reusing reader accepted what the returning one refused\n");
    std::abort();
  }
  FUZZ_CHECK(image.width_px > 0 && image.height_px > 0 && image.width_px <= 8192 && image.height_px <= 8192);
  FUZZ_CHECK(image.pixels.size() == static_cast<std::size_t>(image.width_px) * static_cast<std::size_t>(image.height_px));
  read_png_gray16(path, reused);
  FUZZ_CHECK(reused.width_px == image.width_px && reused.height_px == image.height_px && reused.pixels == image.pixels);
  return 0;
}
