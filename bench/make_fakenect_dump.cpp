// make_fakenect_dump SEQ_DIR DUMP_DIR FRAMES [RATE_HZ]: a simulated 640x480
// TUM-layout sequence as a fakenect dump of FRAMES depth records at RATE_HZ
// (default 30), cycling through the sequence, with accelerometer records, so
// bench/daemon_latency.sh can time the daemon on its live Kinect path (the
// libfreenect callback, the raw-disparity table, no PNG decoding). The dump is
// written by the same code the daemon's fakenect tests use.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "daemon/fakenect_from_sim.hpp"

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5) {
    std::fprintf(stderr, "usage: make_fakenect_dump SEQ_DIR DUMP_DIR FRAMES [RATE_HZ]\n");
    return 2;
  }
  try {
    travd::daemon_test::FakenectDumpSpec spec;
    spec.depth_frames = std::stoi(argv[3]);
    if (argc == 5) spec.rate_hz = std::stod(argv[4]);
    if (spec.depth_frames < 1 || !(spec.rate_hz > 0.0)) throw std::invalid_argument("FRAMES >= 1, RATE_HZ > 0");
    const auto summary = travd::daemon_test::write_fakenect_from_sequence(argv[1], argv[2], spec);
    std::printf("%s: %d depth and %d accelerometer records, %.1f %% of pixels with depth\n", argv[2],
                summary.depth_records, summary.accel_records, 100.0 * summary.valid_pixel_fraction);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_fakenect_dump: %s\n", e.what());
    return 1;
  }
}
