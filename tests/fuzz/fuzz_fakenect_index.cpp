// Fuzz target: the fakenect dump check (kinect/fakenect_dump:
// validate_fakenect_dump), which parses DIR/INDEX.txt with fakenect's own
// "%c-%lf-%u" and looks at the files it names. The input is INDEX.txt,
// written into a scratch dump directory that holds a few records to name:
//   d-1.000000-100   a valid depth record (header line + 640x480 uint16)
//   d-2.000000-200   a depth record one byte short
//   d-3.000000-300   a depth file without a header newline
//   a-1.500000-150   an accelerometer record (12 bytes)
//   r-1.600000-160   an rgb record (not checked: travd never starts video)
// Inputs with a '/' are skipped (a name could reach a FIFO or a device).
// Properties: every refusal is an InputError; the count of depth records is
// at most the number of INDEX lines.
#include <algorithm>
#include <string>

#include "core/error.hpp"
#include "fuzz_support.hpp"
#include "kinect/fakenect_dump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  const std::string_view text = fuzz::as_text(data, size);
  if (text.find('/') != std::string_view::npos) return 0;
  const std::string& dir = fuzz::scratch_dir();
  static const bool records_written = [&] {
    const std::string header = "P5 640 480 65535\n";
    const std::string depth(640u * 480u * 2u, '\x01');
    fuzz::write_file(dir + "/d-1.000000-100", header + depth);
    fuzz::write_file(dir + "/d-2.000000-200", header + depth.substr(1));
    fuzz::write_file(dir + "/d-3.000000-300", std::string(8192, 'x'));
    fuzz::write_file(dir + "/a-1.500000-150", std::string(12, '\0'));
    fuzz::write_file(dir + "/r-1.600000-160", "P6 640 480 255\n");
    return true;
  }();
  (void)records_written;
  fuzz::write_file(dir + "/INDEX.txt", text);
  try {
    const std::size_t depth_records = kinect::validate_fakenect_dump(dir);
    FUZZ_CHECK(depth_records <= static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1);
  } catch (const InputError&) {
  }
  return 0;
}
