// travctl: asks a running travd over its status socket (protocol in
// src/status/status_server.hpp) and prints the answer.
//   travctl [--socket PATH] status              pretty-printed status document
//   travctl [--socket PATH] gravity             the gravity in use, readable
//   travctl [--socket PATH] watch [--period-ms N]   one compact line per update
//   travctl [--socket PATH] config              the daemon's effective config
//   travctl [--socket PATH] snapshot map.png    the current map window as a PNG
// Exit codes: 0 ok, 1 daemon unreachable or it answered with an error, 2 usage.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "io/map_files.hpp"
#include "io/png.hpp"
#include "status/status_server.hpp"

namespace {

class Connection {
 public:
  explicit Connection(const std::string& path) : path_(path) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(address.sun_path)) fail("socket path too long");
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) fail(std::strerror(errno));
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      fail(std::string(std::strerror(errno)) + " (is travd running?)");
    }
  }
  ~Connection() {
    if (fd_ >= 0) ::close(fd_);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void send_line(const nlohmann::json& request) {
    const std::string line = request.dump() + "\n";
    std::size_t sent = 0;
    while (sent < line.size()) {
      const ssize_t n = ::send(fd_, line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail(std::string("send: ") + std::strerror(errno));
      }
      sent += static_cast<std::size_t>(n);
    }
  }

  // One reply line parsed; throws when the daemon closes or sends garbage.
  nlohmann::json read_reply() {
    for (;;) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        const std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        nlohmann::json reply = nlohmann::json::parse(line, nullptr, false);
        if (reply.is_discarded()) fail("daemon sent invalid JSON");
        return reply;
      }
      std::array<char, 65536> chunk{};
      const ssize_t n = ::read(fd_, chunk.data(), chunk.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail("connection closed by daemon");
      buffer_.append(chunk.data(), static_cast<std::size_t>(n));
    }
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("travd status socket " + path_ + ": " + why);
  }
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
};

// Throws when the reply is an error object, so every command reports it alike.
nlohmann::json checked(nlohmann::json reply) {
  if (reply.is_object() && reply.contains("error")) {
    throw std::runtime_error("travd answered: " + reply["error"].dump());
  }
  return reply;
}

void write_snapshot_png(const nlohmann::json& reply, const std::string& png_path) {
  if (!reply.contains("width") || !reply.contains("height") || !reply.contains("cells") ||
      !reply["width"].is_number_integer() || !reply["height"].is_number_integer() || !reply["cells"].is_string()) {
    throw std::runtime_error("snapshot reply lacks width/height/cells");
  }
  const int width = reply["width"].get<int>();
  const int height = reply["height"].get<int>();
  const auto cells = travd::decode_base64(reply["cells"].get<std::string>());
  if (width <= 0 || height <= 0 || !cells ||
      cells->size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::runtime_error("snapshot reply has a bad size or bad base64");
  }
  // Same colours as travd's map.png (src/io/map_files.cpp): green traversable,
  // red non-traversable, yellow unknown, dark grey never observed.
  static constexpr std::array<std::array<std::uint8_t, 3>, 4> kColours{{
      {60, 60, 60},     // 0 unobserved
      {235, 215, 40},   // 1 unknown
      {40, 170, 40},    // 2 traversable
      {210, 30, 30},    // 3 non-traversable
  }};
  // Each cell a square of pixels, as travd's map.png, so a 200 x 200 window
  // is a picture one can read rather than a thumbnail.
  const int scale = travd::map_png_pixels_per_cell(width, height);
  const int image_width = width * scale;
  const int image_height = height * scale;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(image_width) * static_cast<std::size_t>(image_height) * 3);
  for (int y = 0; y < image_height; ++y) {
    // Snapshot row 0 is the lowest y; image row 0 is the top.
    const auto source_row = static_cast<std::size_t>(height - 1 - y / scale);
    for (int x = 0; x < image_width; ++x) {
      const std::size_t source = source_row * static_cast<std::size_t>(width) + static_cast<std::size_t>(x / scale);
      const std::size_t target =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(image_width) + static_cast<std::size_t>(x);
      const std::uint8_t state = (*cells)[source];
      const auto& colour = kColours[state < kColours.size() ? state : 1];
      std::copy(colour.begin(), colour.end(), rgb.begin() + static_cast<std::ptrdiff_t>(3 * target));
    }
  }
  travd::write_png_rgb8(png_path, image_width, image_height, rgb.data());
}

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"travctl: query a running travd over its status socket"};
  std::string socket_path = "/run/travd/status.sock";
  app.add_option("--socket", socket_path, "status socket path")->capture_default_str();
  app.require_subcommand(1);
  auto* status = app.add_subcommand("status", "print the status document");
  auto* gravity = app.add_subcommand("gravity", "print the gravity in use and the camera attitude it implies");
  auto* config = app.add_subcommand("config", "print the daemon's effective configuration");
  auto* watch = app.add_subcommand("watch", "print the status document periodically (one line each)");
  int period_ms = 1000;
  watch->add_option("--period-ms", period_ms, "update period")->capture_default_str()->check(CLI::Range(1, 60000));
  auto* snapshot = app.add_subcommand("snapshot", "write the current map window as a PNG");
  std::string png_path;
  snapshot->add_option("png", png_path, "output PNG path")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    Connection connection(socket_path);
    if (status->parsed()) {
      connection.send_line({{"cmd", "status"}});
      std::cout << checked(connection.read_reply()).dump(2) << "\n";
    } else if (gravity->parsed()) {
      connection.send_line({{"cmd", "status"}});
      print_gravity(checked(connection.read_reply()));
    } else if (config->parsed()) {
      connection.send_line({{"cmd", "config"}});
      const nlohmann::json reply = checked(connection.read_reply());
      std::cout << reply.value("config", std::string()) << "\n";
    } else if (watch->parsed()) {
      connection.send_line({{"cmd", "watch"}, {"period_ms", period_ms}});
      for (;;) std::cout << checked(connection.read_reply()).dump() << std::endl;
    } else if (snapshot->parsed()) {
      connection.send_line({{"cmd", "snapshot"}});
      write_snapshot_png(checked(connection.read_reply()), png_path);
    }
  } catch (const std::exception& e) {
    std::cerr << "travctl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
