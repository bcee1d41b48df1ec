// travctl: asks a running travd over its status socket (protocol in
// src/status/status_server.hpp) and prints the answer.
//   travctl [--socket PATH] status              pretty-printed status document
//   travctl [--socket PATH] gravity             the gravity in use, readable
//   travctl [--socket PATH] watch [--period-ms N] [--count N]
//                                               live dashboard (80 x 24, redrawn in place)
//   travctl [--socket PATH] watch --json [--period-ms N]   one status line per update
//   travctl [--socket PATH] config              the daemon's effective config
//   travctl [--socket PATH] snapshot map.png    the current map window as a picture
//   travctl --version
// Exit codes: 0 ok (status / watch: the daemon is running and not degraded),
// 1 degraded or not running (status / watch), 2 cannot connect or no valid
// answer, 3 usage.
#include <signal.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "connection.hpp"
#include "dashboard.hpp"
#include "io/png.hpp"
#include "snapshot_picture.hpp"
#include "travd_version.h"

namespace {

using travctl::Connection;

constexpr int kExitHealthy = 0, kExitDegraded = 1, kExitUnreachable = 2, kExitUsage = 3;

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

std::string number_or_dash(const nlohmann::json& value, const char* format) {
  if (!value.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, value.get<double>());
  return text;
}

// The gravity in use, for a person checking the camera mounting.
void print_gravity(const nlohmann::json& status) {
  const nlohmann::json gravity = status.value("gravity", nlohmann::json::object());
  const nlohmann::json in_use = gravity.value("in_use", nlohmann::json::object());
  const nlohmann::json limits = gravity.value("mount_limits", nlohmann::json::object());
  std::cout << "gravity source: " << gravity.value("source", "?") << " (fallback " << gravity.value("fallback", "?")
            << ")" << (gravity.value("stale", false) ? ", STALE" : "") << "\n";
  const nlohmann::json g = in_use.value("gravity_cam_mps2", nlohmann::json());
  if (!g.is_array() || g.size() != 3) {
    std::cout << "in use: none (" << in_use.value("from", "none") << ")\n";
    return;
  }
  const double norm = std::sqrt(g[0].get<double>() * g[0].get<double>() + g[1].get<double>() * g[1].get<double>() +
                                g[2].get<double>() * g[2].get<double>());
  std::cout << "in use: from " << in_use.value("from", "?") << ", " << number_or_dash(in_use["age_s"], "%.2f")
            << " s old\n";
  std::cout << "  camera frame (x right, y down, z forward): (" << number_or_dash(g[0], "%+.2f") << ", "
            << number_or_dash(g[1], "%+.2f") << ", " << number_or_dash(g[2], "%+.2f") << ") m/s^2, |g| "
            << number_or_dash(norm, "%.2f") << "; a level camera reads about (0, +9.8, 0)\n";
  std::cout << "  camera pitched " << number_or_dash(in_use["pitch_down_deg"], "%.1f")
            << " deg below the horizon, rolled " << number_or_dash(in_use["roll_deg"], "%.1f")
            << " deg (> 0: right side down)\n";
  std::cout << "  mount check: " << in_use.value("verdict", "?") << (in_use.value("used", false) ? "" : ", NOT USED")
            << " (allowed: pitch " << number_or_dash(limits["pitch_down_min_deg"], "%.0f") << ".."
            << number_or_dash(limits["pitch_down_max_deg"], "%.0f") << " deg down, roll <= "
            << number_or_dash(limits["roll_max_deg"], "%.0f") << " deg; " << gravity.value("implausible_frames", 0)
            << " frames refused)\n";
}

void write_snapshot_png(const nlohmann::json& reply, const std::string& png_path) {
  const travd::RgbImage image = travd::render_map_picture(travctl::picture_from_snapshot(reply));
  travd::write_png_rgb8(png_path, image.width_px, image.height_px, image.rgb.data());
}

// Sleeps period_ms unless interrupted.
void pause_ms(int period_ms) {
  timespec remaining{period_ms / 1000, static_cast<long>(period_ms % 1000) * 1'000'000L};
  while (!g_interrupted.load() && nanosleep(&remaining, &remaining) != 0) {
  }
}

// The dashboard, redrawn in place every period until Ctrl-C (or count frames).
int watch_dashboard(Connection& connection, int period_ms, int count) {
  std::fputs("\x1b[2J\x1b[?25l", stdout);  // clear once, hide the cursor while drawing
  int code = kExitHealthy;
  for (int frame = 0; (count == 0 || frame < count) && !g_interrupted.load(); ++frame) {
    const nlohmann::json status = connection.ask({{"cmd", "status"}});
    // No snapshot yet (a daemon still starting answers with an error): no map.
    const nlohmann::json reply = connection.ask({{"cmd", "snapshot"}}, true);
    std::optional<travd::MapPicture> map;
    if (!reply.contains("error")) map = travctl::picture_from_snapshot(reply);
    std::string screen = "\x1b[H";
    const auto lines = travctl::dashboard_lines(status, map, period_ms);
    for (std::size_t i = 0; i < lines.size(); ++i) screen += lines[i] + "\x1b[K" + (i + 1 < lines.size() ? "\n" : "");
    screen += "\x1b[J";
    std::fputs(screen.c_str(), stdout);
    std::fflush(stdout);
    code = travctl::healthy(status) ? kExitHealthy : kExitDegraded;
    if (count == 0 || frame + 1 < count) pause_ms(period_ms);
  }
  std::fputs("\x1b[?25h\n", stdout);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"travctl: query a running travd over its status socket"};
  app.set_version_flag("--version", std::string("travctl ") + TRAVD_VERSION_FULL);
  std::string socket_path = "/run/travd/status.sock";
  app.add_option("--socket", socket_path, "status socket path")->capture_default_str();
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok / healthy, 1 degraded or not running (status, watch), 2 cannot connect, 3 usage.");
  auto* status = app.add_subcommand("status", "print the status document (exit 1 when degraded)");
  auto* gravity = app.add_subcommand("gravity", "print the gravity in use and the camera attitude it implies");
  auto* config = app.add_subcommand("config", "print the daemon's effective configuration");
  auto* watch = app.add_subcommand("watch", "live dashboard (80x24, redrawn in place); --json: the status stream");
  int period_ms = 1000;
  int count = 0;
  bool json = false;
  watch->add_option("--period-ms", period_ms, "refresh period")->capture_default_str()->check(CLI::Range(10, 60000));
  watch->add_option("--count", count, "stop after this many updates (0: until Ctrl-C)")->check(CLI::Range(0, 1000000));
  watch->add_flag("--json", json, "one compact status document per line, as the daemon streams it");
  auto* snapshot = app.add_subcommand("snapshot", "write the current map window as a PNG picture");
  std::string png_path;
  snapshot->add_option("png", png_path, "output PNG path")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }

  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  try {
    Connection connection(socket_path);
    if (status->parsed()) {
      const nlohmann::json document = connection.ask({{"cmd", "status"}});
      std::cout << document.dump(2) << "\n";
      return travctl::healthy(document) ? kExitHealthy : kExitDegraded;
    }
    if (gravity->parsed()) {
      print_gravity(connection.ask({{"cmd", "status"}}));
    } else if (config->parsed()) {
      std::cout << connection.ask({{"cmd", "config"}}).value("config", std::string()) << "\n";
    } else if (watch->parsed() && json) {
      connection.send_line({{"cmd", "watch"}, {"period_ms", period_ms}});
      int code = kExitHealthy;
      for (int n = 0; (count == 0 || n < count) && !g_interrupted.load(); ++n) {
        const nlohmann::json document = connection.read_reply();
        std::cout << document.dump() << std::endl;
        code = travctl::healthy(document) ? kExitHealthy : kExitDegraded;
      }
      return code;
    } else if (watch->parsed()) {
      return watch_dashboard(connection, period_ms, count);
    } else if (snapshot->parsed()) {
      write_snapshot_png(connection.ask({{"cmd", "snapshot"}}), png_path);
    }
  } catch (const travctl::Unreachable& e) {
    std::cerr << "travctl: " << e.what() << "\n";
    return kExitUnreachable;
  } catch (const std::exception& e) {
    std::cerr << "travctl: " << e.what() << "\n";
    return kExitUnreachable;
  }
  return kExitHealthy;
}
