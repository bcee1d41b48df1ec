// Fuzz target: the TUM sequence text parsers (acquire/tum_sequence:
// depth.txt, groundtruth.txt, accelerometer.txt, calibration.txt), through
// TumSequence::open, which reads files: the input is written into a scratch
// sequence directory that also holds one valid 16-bit depth PNG, d.png (4x3).
//
// Input: the four files' texts in that order, separated by lines "@@"; a
// missing part means the file is absent (an empty part: an empty file).
// Inputs with a '/' are skipped: a path could name a FIFO or a device and
// block the fuzzer; what is fuzzed is the parsing, not path resolution.
// Properties: every refusal is an InputError; an opened sequence has frames
// with strictly increasing timestamps, positive focal lengths and depth
// scale, finite gravity, proper rotations; load_depth of frame 0 works.
#include <array>
#include <cmath>

#include "acquire/tum_sequence.hpp"
#include "core/error.hpp"
#include "fuzz_support.hpp"
#include "io/png.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  namespace fs = std::filesystem;
  std::string_view text = fuzz::as_text(data, size);
  if (text.find('/') != std::string_view::npos) return 0;
  const std::string& dir = fuzz::scratch_dir();
  static const bool png_written = [&] {
    const std::array<std::uint16_t, 12> pixels{0, 5000, 10000, 65535, 1, 2, 3, 4, 5, 6, 7, 8};
    write_png_gray16(dir + "/d.png", 4, 3, pixels.data());
    return true;
  }();
  (void)png_written;

  const std::array<const char*, 4> names{"depth.txt", "groundtruth.txt", "accelerometer.txt", "calibration.txt"};
  for (const char* name : names) {
    const std::string path = dir + "/" + name;
    if (text.data() == nullptr) {
      std::error_code ec;
      fs::remove(path, ec);
      continue;
    }
    const std::size_t cut = text.find("\n@@\n");
    fuzz::write_file(path, text.substr(0, cut));
    text = cut == std::string_view::npos ? std::string_view() : text.substr(cut + 4);
  }

  try {
    const TumSequence sequence = TumSequence::open(dir, 0.05);
    FUZZ_CHECK(sequence.size() > 0);
    FUZZ_CHECK(sequence.intrinsics().fx_px > 0.0 && sequence.intrinsics().fy_px > 0.0);
    FUZZ_CHECK(sequence.depth_units_per_m() > 0.0 && std::isfinite(sequence.depth_units_per_m()));
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const TumFrame& frame = sequence.frame(i);
      if (i > 0) FUZZ_CHECK(frame.timestamp_s > sequence.frame(i - 1).timestamp_s);
      if (frame.gravity_cam) FUZZ_CHECK(frame.gravity_cam->allFinite());
      if (frame.camera_to_world) {
        const Eigen::Matrix3d r = frame.camera_to_world->linear();
        FUZZ_CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-6);
        FUZZ_CHECK(frame.camera_to_world->translation().allFinite());
      }
    }
    DepthImage depth;
    travd::TumSequence::LoadScratch scratch;
    try {
      sequence.load_depth(0, depth, scratch);
      FUZZ_CHECK(depth.width_px == 4 && depth.height_px == 3);
    } catch (const InputError&) {
      // Frame 0 may be another file than d.png (any name without a '/').
    }
  } catch (const InputError&) {
  }
  return 0;
}
