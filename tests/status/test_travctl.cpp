// Runs the built travctl binary (path from TRAVCTL_PATH) against a server in this process.
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <sys/wait.h>

#include "status/status_server.hpp"

namespace {
namespace fs = std::filesystem;

struct Run {
  int exit_code;
  std::string output;
};

Run run(const std::string& arguments, const fs::path& dir, const std::string& prefix = "") {
  const fs::path out = dir / "travctl.out";
  const std::string command = prefix + std::string(TRAVCTL_PATH) + " " + arguments + " >" + out.string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(out);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1,
          std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>())};
}

std::uint32_t big_endian_u32(const std::string& bytes, std::size_t offset) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) value = (value << 8) | static_cast<unsigned char>(bytes[offset + i]);
  return value;
}
}  // namespace

TEST_CASE("travctl status, snapshot and unreachable daemon", "[status][travctl]") {
  std::random_device random;
  const fs::path dir = fs::temp_directory_path() / ("travctl_" + std::to_string(random()));
  fs::create_directories(dir);
  travd::StatusServerConfig config;
  config.socket_path = (dir / "status.sock").string();
  travd::StatusServer server(config);
  server.set_status_provider([] {
    return nlohmann::json{
        {"frames", 1234},
        {"gravity",
         {{"source", "kinect"},
          {"fallback", "none"},
          {"stale", false},
          {"implausible_frames", 3},
          {"mount_limits", {{"pitch_down_min_deg", -30.0}, {"pitch_down_max_deg", 70.0}, {"roll_max_deg", 45.0}}},
          {"in_use",
           {{"from", "kinect"},
            {"gravity_cam_mps2", {0.1, 9.2, 3.36}},
            {"pitch_down_deg", 20.0},
            {"roll_deg", 0.6},
            {"age_s", 0.04},
            {"verdict", "plausible"},
            {"used", true}}}}}};
  });
  server.set_snapshot_provider([]() -> std::optional<travd::CellStateSnapshot> {
    travd::CellStateSnapshot s;
    s.width_cells = 9;
    s.height_cells = 4;
    s.cell_states.assign(36, 2);
    return s;
  });
  server.start();

  const Run status = run("--socket " + config.socket_path + " status", dir);
  CHECK(status.exit_code == 0);
  const auto document = nlohmann::json::parse(status.output);
  CHECK(document["frames"] == 1234);
  CHECK(document.contains("status_socket"));
  CHECK(status.output.find("\n  ") != std::string::npos);  // pretty-printed

  const Run gravity = run("--socket " + config.socket_path + " gravity", dir);
  CHECK(gravity.exit_code == 0);
  INFO(gravity.output);
  CHECK(gravity.output.find("from kinect, 0.04 s old") != std::string::npos);
  CHECK(gravity.output.find("(+0.10, +9.20, +3.36) m/s^2, |g| 9.79") != std::string::npos);
  CHECK(gravity.output.find("pitched 20.0 deg below the horizon, rolled 0.6 deg") != std::string::npos);
  CHECK(gravity.output.find("mount check: plausible (allowed: pitch -30..70 deg down, roll <= 45 deg; 3 frames") !=
        std::string::npos);

  const fs::path png = dir / "map.png";
  const Run snapshot = run("--socket " + config.socket_path + " snapshot " + png.string(), dir);
  CHECK(snapshot.exit_code == 0);
  std::ifstream in(png, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 24);
  CHECK(bytes.substr(1, 3) == "PNG");
  // 9 x 4 cells, each drawn 8 px square (the cap of map_png_pixels_per_cell).
  CHECK(big_endian_u32(bytes, 16) == 72u);  // IHDR width
  CHECK(big_endian_u32(bytes, 20) == 32u);  // IHDR height

  // watch never ends by itself: head ends it after 5 updates (travctl dies of
  // the broken pipe), however long a loaded machine takes to start it, and
  // coreutils timeout bounds a travctl that would not stop. Counting the
  // lines printed in a fixed time instead fails on a busy machine.
  const auto watch_start = std::chrono::steady_clock::now();
  const Run watch =
      run("--socket " + config.socket_path + " watch --period-ms 20 | head -n 5", dir, "timeout 20 ");
  const auto watch_elapsed = std::chrono::steady_clock::now() - watch_start;
  CHECK(watch.exit_code == 0);
  std::size_t lines = 0;
  for (std::size_t start = 0, end = watch.output.find('\n'); end != std::string::npos;
       start = end + 1, end = watch.output.find('\n', start)) {
    CHECK(nlohmann::json::parse(watch.output.substr(start, end - start))["frames"] == 1234);
    ++lines;
  }
  CHECK(lines == 5);
  // The first update is immediate, the next four come a period apart: the
  // server keeps the period (a lower bound holds on any machine).
  CHECK(watch_elapsed >= std::chrono::milliseconds(4 * 20 - 5));
  CHECK(watch_elapsed < std::chrono::seconds(20));

  server.stop();
  const Run unreachable = run("--socket " + config.socket_path + " status", dir);
  CHECK(unreachable.exit_code == 1);
  CHECK(unreachable.output.find(config.socket_path) != std::string::npos);
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}
