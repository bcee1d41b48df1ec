#include "status/status_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include "core/error.hpp"

namespace travd {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kDefaultWatchPeriodMs = 1000;
constexpr int kMaxWatchPeriodMs = 60000;
constexpr int kIdlePollMs = 1000;

std::string errno_text(int error) { return std::string(std::strerror(error)) + " (errno " + std::to_string(error) + ")"; }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

struct StatusServer::Client {
  int fd = -1;
  std::string input;
  std::string output;
  std::size_t output_sent = 0;  // bytes of `output` already written
  bool close_after_flush = false;
  bool dead = false;
  int watch_period_ms = 0;  // 0 = not watching
  Clock::time_point next_watch{};
  int consecutive_dropped = 0;

  [[nodiscard]] std::size_t pending() const { return output.size() - output_sent; }
};

nlohmann::json to_json(const StatusSocketCounters& c) {
  return {{"clients", c.clients},
          {"clients_accepted", c.clients_accepted},
          {"clients_refused", c.clients_refused},
          {"requests", c.requests},
          {"errors", c.errors},
          {"dropped_updates", c.dropped_updates},
          {"disconnected_slow_clients", c.disconnected_slow_clients},
          {"disconnected_long_lines", c.disconnected_long_lines}};
}

StatusServer::StatusServer(StatusServerConfig config) : config_(std::move(config)) {}

StatusServer::~StatusServer() { stop(); }

void StatusServer::set_status_provider(StatusProvider provider) { status_provider_ = std::move(provider); }
void StatusServer::set_snapshot_provider(SnapshotProvider provider) { snapshot_provider_ = std::move(provider); }
void StatusServer::set_config_text(std::string text) { config_text_ = std::move(text); }

StatusSocketCounters StatusServer::counters() const {
  StatusSocketCounters c;
  c.clients = counters_.clients.load(std::memory_order_relaxed);
  c.clients_accepted = counters_.clients_accepted.load(std::memory_order_relaxed);
  c.clients_refused = counters_.clients_refused.load(std::memory_order_relaxed);
  c.requests = counters_.requests.load(std::memory_order_relaxed);
  c.errors = counters_.errors.load(std::memory_order_relaxed);
  c.dropped_updates = counters_.dropped_updates.load(std::memory_order_relaxed);
  c.disconnected_slow_clients = counters_.disconnected_slow_clients.load(std::memory_order_relaxed);
  c.disconnected_long_lines = counters_.disconnected_long_lines.load(std::memory_order_relaxed);
  return c;
}

void StatusServer::start() {
  if (running()) return;
  const std::string& path = config_.socket_path;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(address.sun_path)) {
    throw InputError(path, "status socket path is empty or longer than " +
                               std::to_string(sizeof(address.sun_path) - 1) + " bytes");
  }
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);

  struct stat existing{};
  if (::lstat(path.c_str(), &existing) == 0) {
    if (!S_ISSOCK(existing.st_mode)) {
      throw InputError(path, "exists and is not a socket; refusing to replace it");
    }
    // A socket file left by a daemon that died: nobody can be listening on it
    // if we are the only daemon (systemd guarantees that), so replace it.
    if (::unlink(path.c_str()) != 0) throw InputError(path, "cannot remove stale socket: " + errno_text(errno));
  } else if (errno != ENOENT) {
    throw InputError(path, "cannot stat: " + errno_text(errno));
  }

  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw InputError(path, "socket: " + errno_text(errno));
  const auto fail = [&](const char* what) {
    const int error = errno;
    close_fd(listen_fd_);
    close_fd(wake_read_fd_);
    close_fd(wake_write_fd_);
    throw InputError(path, std::string(what) + ": " + errno_text(error));
  };
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) fail("bind");
  if (::chmod(path.c_str(), static_cast<mode_t>(config_.socket_mode & 07777u)) != 0) {
    ::unlink(path.c_str());
    fail("chmod");
  }
  if (::listen(listen_fd_, 64) != 0) {
    ::unlink(path.c_str());
    fail("listen");
  }
  std::array<int, 2> wake{};
  if (::pipe2(wake.data(), O_NONBLOCK | O_CLOEXEC) != 0) {
    ::unlink(path.c_str());
    fail("pipe2");
  }
  wake_read_fd_ = wake[0];
  wake_write_fd_ = wake[1];
  thread_ = std::thread([this] { run(); });
}

void StatusServer::stop() {
  if (!thread_.joinable()) return;
  const char byte = 1;
  // The pipe is non-blocking and only needs one byte; a full pipe already wakes.
  [[maybe_unused]] const ssize_t written = ::write(wake_write_fd_, &byte, 1);
  thread_.join();
  for (auto& client : clients_) close_fd(client->fd);
  clients_.clear();
  counters_.clients.store(0, std::memory_order_relaxed);
  close_fd(listen_fd_);
  close_fd(wake_read_fd_);
  close_fd(wake_write_fd_);
  ::unlink(config_.socket_path.c_str());
}

std::string StatusServer::error_line(std::string_view message) {
  counters_.errors.fetch_add(1, std::memory_order_relaxed);
  return nlohmann::json{{"error", message}}.dump() + "\n";
}

std::string StatusServer::status_line() {
  nlohmann::json document = nlohmann::json::object();
  if (status_provider_) {
    try {
      nlohmann::json provided = status_provider_();
      document = provided.is_object() ? std::move(provided) : nlohmann::json{{"status", std::move(provided)}};
    } catch (const std::exception& e) {
      return error_line(std::string("status provider failed: ") + e.what());
    }
  }
  document["status_socket"] = to_json(counters());
  return document.dump() + "\n";
}

void StatusServer::queue_reply(Client& client, const std::string& line) {
  if (client.pending() + line.size() > config_.max_output_bytes) {
    // A reply we owe does not fit: the client asked and does not read.
    counters_.disconnected_slow_clients.fetch_add(1, std::memory_order_relaxed);
    client.dead = true;
    return;
  }
  client.output += line;
}

bool StatusServer::queue_watch_update(Client& client, const std::string& line) {
  if (client.pending() + line.size() > config_.max_output_bytes) {
    counters_.dropped_updates.fetch_add(1, std::memory_order_relaxed);
    if (++client.consecutive_dropped >= config_.max_consecutive_dropped_updates) {
      counters_.disconnected_slow_clients.fetch_add(1, std::memory_order_relaxed);
      client.dead = true;
    }
    return false;
  }
  client.consecutive_dropped = 0;
  client.output += line;
  return true;
}

void StatusServer::handle_line(Client& client, std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_not_of(" \t") == std::string_view::npos) return;  // blank keep-alive lines
  counters_.requests.fetch_add(1, std::memory_order_relaxed);
  const nlohmann::json request = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded()) return queue_reply(client, error_line("invalid JSON"));
  if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
    return queue_reply(client, error_line("request must be an object with a string \"cmd\""));
  }
  const std::string cmd = request["cmd"].get<std::string>();
  if (cmd == "status") return queue_reply(client, status_line());
  if (cmd == "config") return queue_reply(client, nlohmann::json{{"config", config_text_}}.dump() + "\n");
  if (cmd == "watch") {
    int period_ms = kDefaultWatchPeriodMs;
    if (request.contains("period_ms")) {
      if (!request["period_ms"].is_number()) return queue_reply(client, error_line("period_ms must be a number"));
      const double requested = request["period_ms"].get<double>();
      period_ms = static_cast<int>(std::clamp(requested, static_cast<double>(config_.min_watch_period_ms),
                                              static_cast<double>(kMaxWatchPeriodMs)));
    }
    client.watch_period_ms = period_ms;
    client.next_watch = Clock::now() + std::chrono::milliseconds(period_ms);
    return queue_reply(client, status_line());
  }
  if (cmd == "snapshot") {
    if (!snapshot_provider_) return queue_reply(client, error_line("no map snapshot available"));
    std::optional<CellStateSnapshot> snapshot;
    try {
      snapshot = snapshot_provider_();
    } catch (const std::exception& e) {
      return queue_reply(client, error_line(std::string("snapshot provider failed: ") + e.what()));
    }
    if (!snapshot) return queue_reply(client, error_line("no map snapshot available yet"));
    const auto cells = static_cast<std::size_t>(std::max(0, snapshot->width_cells)) *
                       static_cast<std::size_t>(std::max(0, snapshot->height_cells));
    if (snapshot->cell_states.size() != cells) return queue_reply(client, error_line("snapshot size mismatch"));
    nlohmann::json reply = snapshot->extra.is_object() ? snapshot->extra : nlohmann::json::object();
    reply["width"] = snapshot->width_cells;
    reply["height"] = snapshot->height_cells;
    reply["cells"] = encode_base64(snapshot->cell_states.data(), snapshot->cell_states.size());
    return queue_reply(client, reply.dump() + "\n");
  }
  queue_reply(client, error_line("unknown cmd \"" + cmd + "\""));
}

void StatusServer::read_client(Client& client) {
  std::array<char, 4096> buffer{};
  for (;;) {
    const ssize_t got = ::read(client.fd, buffer.data(), buffer.size());
    if (got == 0) {
      client.dead = true;
      return;
    }
    if (got < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) client.dead = true;
      return;
    }
    client.input.append(buffer.data(), static_cast<std::size_t>(got));
    std::size_t start = 0;
    for (std::size_t newline = client.input.find('\n'); newline != std::string::npos;
         newline = client.input.find('\n', start)) {
      if (newline - start > config_.max_request_bytes) break;
      handle_line(client, std::string_view(client.input).substr(start, newline - start));
      start = newline + 1;
      if (client.dead) return;
    }
    client.input.erase(0, start);
    const std::size_t partial = client.input.find('\n');
    if ((partial == std::string::npos ? client.input.size() : partial) > config_.max_request_bytes) {
      counters_.disconnected_long_lines.fetch_add(1, std::memory_order_relaxed);
      client.input.clear();
      client.output += error_line("request line too long");
      client.close_after_flush = true;
      return;
    }
  }
}

void StatusServer::flush_client(Client& client) {
  while (client.pending() > 0) {
    const ssize_t sent =
        ::send(client.fd, client.output.data() + client.output_sent, client.pending(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) client.dead = true;
      break;
    }
    client.output_sent += static_cast<std::size_t>(sent);
  }
  if (client.pending() == 0) {
    client.output.clear();
    client.output_sent = 0;
    if (client.close_after_flush) client.dead = true;
  } else if (client.output_sent > config_.max_output_bytes / 2) {
    client.output.erase(0, client.output_sent);  // keep the buffer bounded without per-send copies
    client.output_sent = 0;
  }
}

void StatusServer::accept_clients() {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN, or a transient error (EMFILE, ECONNABORTED): retry on next poll
    if (static_cast<int>(clients_.size()) >= config_.max_clients) {
      counters_.clients_refused.fetch_add(1, std::memory_order_relaxed);
      const std::string line = error_line("too many clients");
      [[maybe_unused]] const ssize_t sent = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      continue;
    }
    auto client = std::make_unique<Client>();
    client->fd = fd;
    clients_.push_back(std::move(client));
    counters_.clients_accepted.fetch_add(1, std::memory_order_relaxed);
    counters_.clients.store(clients_.size(), std::memory_order_relaxed);
  }
}

void StatusServer::run() {
  std::vector<pollfd> fds;
  for (;;) {
    const Clock::time_point now = Clock::now();
    int timeout_ms = kIdlePollMs;
    for (const auto& client : clients_) {
      if (client->watch_period_ms <= 0) continue;
      const auto until = std::chrono::ceil<std::chrono::milliseconds>(client->next_watch - now).count();
      timeout_ms = std::min(timeout_ms, static_cast<int>(std::max<std::int64_t>(0, until)));
    }
    fds.clear();
    fds.push_back({wake_read_fd_, POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const auto& client : clients_) {
      short events = client->close_after_flush ? short{0} : short{POLLIN};
      if (client->pending() > 0) events = static_cast<short>(events | POLLOUT);
      fds.push_back({client->fd, events, 0});
    }
    const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
    if (ready < 0 && errno != EINTR) return;
    if (fds[0].revents != 0) return;  // stop()
    if (fds[1].revents & POLLIN) accept_clients();

    // Clients accepted just now are not in `fds`; they are polled next round.
    const std::size_t polled = fds.size() - 2;
    for (std::size_t i = 0; i < polled; ++i) {
      Client& client = *clients_[i];
      const short revents = fds[i + 2].revents;
      if (revents & (POLLERR | POLLNVAL)) client.dead = true;
      if (!client.dead && !client.close_after_flush && (revents & (POLLIN | POLLHUP))) read_client(client);
    }

    // Watch updates: one serialisation per round shared by every due watcher.
    const Clock::time_point after = Clock::now();
    std::optional<std::string> update;
    for (auto& client : clients_) {
      if (client->dead || client->watch_period_ms <= 0 || client->next_watch > after) continue;
      if (!update) update = status_line();
      queue_watch_update(*client, *update);
      client->next_watch += std::chrono::milliseconds(client->watch_period_ms);
      if (client->next_watch < after) client->next_watch = after + std::chrono::milliseconds(client->watch_period_ms);
    }

    for (auto& client : clients_) {
      if (!client->dead && client->pending() > 0) flush_client(*client);
    }
    const auto removed = std::remove_if(clients_.begin(), clients_.end(), [](const std::unique_ptr<Client>& c) {
      if (!c->dead) return false;
      ::close(c->fd);
      return true;
    });
    clients_.erase(removed, clients_.end());
    counters_.clients.store(clients_.size(), std::memory_order_relaxed);
  }
}

// ------------------------------------------------------------------- base64

namespace {
constexpr std::string_view kBase64Alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}
}  // namespace

std::string encode_base64(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::size_t left = std::min<std::size_t>(3, size - i);
    std::uint32_t group = static_cast<std::uint32_t>(data[i]) << 16;
    if (left > 1) group |= static_cast<std::uint32_t>(data[i + 1]) << 8;
    if (left > 2) group |= data[i + 2];
    out += kBase64Alphabet[(group >> 18) & 63u];
    out += kBase64Alphabet[(group >> 12) & 63u];
    out += left > 1 ? kBase64Alphabet[(group >> 6) & 63u] : '=';
    out += left > 2 ? kBase64Alphabet[group & 63u] : '=';
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text) {
  if (text.size() % 4 != 0) return std::nullopt;
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int padding = last ? (text[i + 3] == '=') + (text[i + 2] == '=' && text[i + 3] == '=') : 0;
    std::uint32_t group = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (k >= 4 - static_cast<std::size_t>(padding)) {
        group <<= 6;
        continue;
      }
      const int value = base64_value(text[i + k]);
      if (value < 0) return std::nullopt;
      group = (group << 6) | static_cast<std::uint32_t>(value);
    }
    out.push_back(static_cast<std::uint8_t>(group >> 16));
    if (padding < 2) out.push_back(static_cast<std::uint8_t>((group >> 8) & 0xFFu));
    if (padding < 1) out.push_back(static_cast<std::uint8_t>(group & 0xFFu));
  }
  return out;
}

}  // namespace travd
