// Runs the built travctl binary (path from TRAVCTL_PATH) against a server in this process.
#include <atomic>
#include <catch2/catch.hpp>
#include <regex>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <sys/wait.h>

#include "io/map_picture.hpp"
#include "support/png_read.hpp"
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


// The terminal's view of the dashboard: escape sequences take no columns,
// a UTF-8 character takes one.
std::string strip_ansi(const std::string& text) { return std::regex_replace(text, std::regex("\x1b\\[[0-9;?]*[A-Za-z]"), ""); }

std::size_t columns(const std::string& line) {
  std::size_t n = 0;
  for (const char c : line) n += (static_cast<unsigned char>(c) & 0xc0) != 0x80;
  return n;
}

std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

std::vector<std::string> split(const std::string& text, const std::string& separator) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t end; (end = text.find(separator, start)) != std::string::npos; start = end + separator.size()) {
    parts.push_back(text.substr(start, end - start));
  }
  parts.push_back(text.substr(start));
  return parts;
}

fs::path fresh_directory() {
  std::random_device random;
  const fs::path dir = fs::temp_directory_path() / ("travctl_" + std::to_string(random()));
  fs::create_directories(dir);
  return dir;
}

// A status socket that answers like a running daemon, degraded or not.
struct FakeDaemon {
  explicit FakeDaemon(const fs::path& dir) {
    config.socket_path = (dir / "status.sock").string();
    server = std::make_unique<travd::StatusServer>(config);
    server->set_status_provider([this] {
      const bool bad = degraded.load();
      return nlohmann::json{
          {"version", "9.8.7"},
          {"state", "running"},
          {"uptime_s", 12.5},
          {"degraded", {{"bits", bad ? 1 : 0}, {"reasons", bad ? nlohmann::json{"input_stale"} : nlohmann::json::array()}}},
          {"frames", 1234},
          {"latency", {{"arrival_to_publish", {{"p50_ms", 12.5}, {"p99_ms", 40.0}, {"max_ms", 61.0}}}}},
          {"stages", {{"label", {{"p50_ms", 3.25}, {"p99_ms", 9.5}, {"dropped", 2}}}}},
          {"pose", {{"source", "icp"}, {"good", 800}, {"unreliable", 12}, {"unavailable", 0},
                    {"reasons", {{"icp_degenerate", 12}}},
                    {"icp", {{"lost", 0}, {"degenerate", 12}, {"weak_axes", "tx,ty"}}}}},
          {"map", {{"map_sequence", 812}, {"traversable", 3015}, {"non_traversable", 885}, {"unknown", 20}}},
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
    server->set_snapshot_provider([this]() -> std::optional<travd::CellStateSnapshot> {
      travd::CellStateSnapshot s;
      s.width_cells = 9;
      s.height_cells = 4;
      s.cell_states.assign(36, 2);
      s.cell_states[8] = 3;  // row 0 (lowest y), last column
      s.extra = {{"cell_m", 0.04},
                 {"origin_x_m", 0.0},
                 {"origin_y_m", 0.0},
                 {"robot", {{"x_m", 0.18}, {"y_m", 0.08}, {"heading_rad", 0.0}}},
                 {"path_m", {{0.02, 0.08}, {0.18, 0.08}}},
                 {"degraded", degraded.load() ? nlohmann::json{"input_stale"} : nlohmann::json::array()}};
      return s;
    });
    server->start();
  }
  travd::StatusServerConfig config;
  std::unique_ptr<travd::StatusServer> server;
  std::atomic<bool> degraded{false};
};

}  // namespace

TEST_CASE("travctl status and gravity; exit 0 healthy, 1 degraded, 2 unreachable", "[status][travctl]") {
  const fs::path dir = fresh_directory();
  FakeDaemon daemon(dir);
  const std::string socket = "--socket " + daemon.config.socket_path;

  const Run status = run(socket + " status", dir);
  CHECK(status.exit_code == 0);
  const auto document = nlohmann::json::parse(status.output);
  CHECK(document["frames"] == 1234);
  CHECK(document.contains("status_socket"));
  CHECK(status.output.find("\n  ") != std::string::npos);  // pretty-printed
  daemon.degraded = true;
  CHECK(run(socket + " status", dir).exit_code == 1);
  daemon.degraded = false;

  const Run gravity = run(socket + " gravity", dir);
  CHECK(gravity.exit_code == 0);
  INFO(gravity.output);
  CHECK(gravity.output.find("from kinect, 0.04 s old") != std::string::npos);
  CHECK(gravity.output.find("(+0.10, +9.20, +3.36) m/s^2, |g| 9.79") != std::string::npos);
  CHECK(gravity.output.find("pitched 20.0 deg below the horizon, rolled 0.6 deg") != std::string::npos);
  CHECK(gravity.output.find("mount check: plausible (allowed: pitch -30..70 deg down, roll <= 45 deg; 3 frames") !=
        std::string::npos);

  CHECK(run(socket + " no-such-command", dir).exit_code == 3);
  const Run version = run("--version", dir);
  CHECK(version.exit_code == 0);
  CHECK(version.output.rfind("travctl ", 0) == 0);

  daemon.server->stop();
  for (const char* command : {" status", " watch --count 1", " watch --json --count 1", " snapshot x.png"}) {
    const Run unreachable = run(socket + command, dir);
    INFO(command << ": " << unreachable.output);
    CHECK(unreachable.exit_code == 2);
    CHECK(unreachable.output.find(daemon.config.socket_path) != std::string::npos);
  }
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}

TEST_CASE("travctl snapshot draws the robot, its path, the legend and the banner", "[status][travctl]") {
  const fs::path dir = fresh_directory();
  FakeDaemon daemon(dir);
  const std::string socket = "--socket " + daemon.config.socket_path;

  // The picture travctl should draw, for the layout: 9 x 4 cells, 8 px each
  // (the cap of map_png_pixels_per_cell), row 0 of the reply at the bottom.
  travd::MapPicture expected;
  expected.width_cells = 9;
  expected.height_cells = 4;
  expected.states.assign(36, 2);
  expected.robot = travd::PlanarPose{0.18, 0.08, 0.0};
  expected.path_m = {{0.02, 0.08}, {0.18, 0.08}};
  for (const bool degraded : {false, true}) {
    daemon.degraded = degraded;
    expected.degraded_reasons = degraded ? std::vector<std::string>{"input_stale"} : std::vector<std::string>{};
    const travd::MapPictureLayout layout = travd::layout_map_picture(expected);
    const fs::path png = dir / "map.png";
    const Run snapshot = run(socket + " snapshot " + png.string(), dir);
    REQUIRE(snapshot.exit_code == 0);
    const travd::RgbImage image = travd::test::read_rgb_png(png);
    INFO("degraded " << degraded);
    CHECK(image.width_px == layout.width_px);
    CHECK(image.height_px == layout.height_px);
    CHECK(image.width_px >= 72);
    CHECK(image.height_px > 32 + layout.banner_height_px);  // cells, then the legend
    const auto robot = layout.pixel_of(0.18, 0.08);
    CHECK(image.at(static_cast<int>(robot[0]), static_cast<int>(robot[1])) == travd::kRobotRgb);
    const auto tip = layout.pixel_of(0.18 + (layout.arrow_length_px - 3) * 0.04 / 8, 0.08);
    CHECK(image.at(static_cast<int>(tip[0]), static_cast<int>(tip[1])) == travd::kRobotRgb);
    const auto path = layout.pixel_of(0.04, 0.08);
    CHECK(image.at(static_cast<int>(path[0]), static_cast<int>(path[1])) == travd::kPathRgb);
    // The blocked cell: reply row 0 is the picture's bottom row.
    CHECK(image.at(8 * 8 + 4, layout.map_y_px + 3 * 8 + 4) == travd::kNonTraversableRgb);
    CHECK(image.at(4, layout.map_y_px + 4) == travd::kTraversableRgb);
    bool legend_has_unknown = false;
    for (int y = layout.legend_y_px; y < image.height_px; ++y) {
      for (int x = 0; x < image.width_px; ++x) legend_has_unknown |= image.at(x, y) == travd::kUnknownRgb;
    }
    CHECK(legend_has_unknown);
    CHECK((layout.banner_height_px > 0) == degraded);
    CHECK((image.at(0, 0) == travd::kBannerRgb) == degraded);
  }
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}

TEST_CASE("travctl watch: a dashboard within 80 x 24, redrawn in place; --json streams", "[status][travctl]") {
  const fs::path dir = fresh_directory();
  FakeDaemon daemon(dir);
  const std::string socket = "--socket " + daemon.config.socket_path;

  for (const bool degraded : {false, true}) {
    daemon.degraded = degraded;
    const Run watch = run(socket + " watch --count 3 --period-ms 20", dir, "timeout 20 ");
    INFO(watch.output);
    CHECK(watch.exit_code == (degraded ? 1 : 0));
    // Each frame starts with cursor-home and clears what it does not overwrite.
    const std::vector<std::string> frames = split(watch.output, "\x1b[H");
    REQUIRE(frames.size() == 4);  // before the first home: the initial clear
    for (std::size_t f = 1; f < frames.size(); ++f) {
      const std::string& frame = frames[f];
      CHECK(frame.find("\x1b[J") != std::string::npos);
      const std::vector<std::string> lines = split(strip_ansi(frame), "\n");
      CHECK(lines.size() <= 24);
      for (const std::string& line : lines) {
        INFO(line);
        CHECK(columns(line) <= 80);
      }
      const std::string text = strip_ansi(frame);
      CHECK(text.find("travd 9.8.7  running") != std::string::npos);
      CHECK(text.find(degraded ? "DEGRADED: input_stale" : "HEALTHY") != std::string::npos);
      CHECK(text.find("latency  p50 12.5  p99 40.0  max 61.0 ms") != std::string::npos);
      CHECK(text.find("label       3.25    9.50  2") != std::string::npos);
      CHECK(text.find("icp    lost 0, degenerate 12, weak tx,ty") != std::string::npos);
      CHECK(text.find("robot    (0.18, 0.08) m, heading 0 deg") != std::string::npos);
      CHECK(text.find("traversable") != std::string::npos);  // the legend
      // The map in coloured half blocks: traversable, blocked and the robot,
      // each once more than the legend's swatch (foreground and background).
      CHECK(frame.find("\u2580") != std::string::npos);
      CHECK(occurrences(frame, ";5;34m") > 2);
      CHECK(occurrences(frame, ";5;160m") > 2);
      CHECK(occurrences(frame, ";5;27m") > 2);
    }
  }

  daemon.degraded = false;
  const auto watch_start = std::chrono::steady_clock::now();
  const Run json = run(socket + " watch --json --period-ms 20 --count 5", dir, "timeout 20 ");
  const auto watch_elapsed = std::chrono::steady_clock::now() - watch_start;
  CHECK(json.exit_code == 0);
  std::size_t lines = 0;
  for (std::size_t start = 0, end = json.output.find('\n'); end != std::string::npos;
       start = end + 1, end = json.output.find('\n', start)) {
    CHECK(nlohmann::json::parse(json.output.substr(start, end - start))["frames"] == 1234);
    ++lines;
  }
  CHECK(lines == 5);
  // The first update is immediate, the next four come a period apart: the
  // server keeps the period (a lower bound holds on any machine).
  CHECK(watch_elapsed >= std::chrono::milliseconds(4 * 20 - 5));
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}
