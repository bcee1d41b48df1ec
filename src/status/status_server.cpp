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

constexpr int kDefaultWatchPeriodMs = 1000;
constexpr int kMaxWatchPeriodMs = 60000;
constexpr int kIdlePollMs = 1000;

std::string errno_text(int error) { return std::string(std::strerror(error)) + " (errno " + std::to_string(error) + ")"; }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// The directory part of a socket path ("." for a bare name).
std::string directory_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// At most max_bytes of a valid UTF-8 string, cut at a character boundary
// (nlohmann::json refuses to dump a string cut inside a character).
std::string_view utf8_prefix(std::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return text;
  std::size_t end = max_bytes;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0u) == 0x80u) --end;
  return text.substr(0, end);
}

std::string seconds_text(int ms) {
  const int tenths = (ms + 50) / 100;
  return std::to_string(tenths / 10) + (tenths % 10 != 0 ? "." + std::to_string(tenths % 10) : "") + " s";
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
  // Timeouts (see the header): the last complete request (or the connect),
  // the first byte of the unfinished request line, the last byte a closing
  // connection took.
  Clock::time_point last_request{};
  Clock::time_point partial_since{};
  Clock::time_point closing_progress{};

  [[nodiscard]] std::size_t pending() const { return output.size() - output_sent; }
};

nlohmann::json to_json(const StatusSocketCounters& c) {
  return {{"clients", c.clients},
          {"clients_accepted", c.clients_accepted},
          {"clients_evicted", c.clients_evicted},
          {"requests", c.requests},
          {"errors", c.errors},
          {"dropped_updates", c.dropped_updates},
          {"disconnected_slow_clients", c.disconnected_slow_clients},
          {"disconnected_long_lines", c.disconnected_long_lines},
          {"disconnected_idle", c.disconnected_idle},
          {"disconnected_stalled_requests", c.disconnected_stalled_requests}};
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
  c.clients_evicted = counters_.clients_evicted.load(std::memory_order_relaxed);
  c.requests = counters_.requests.load(std::memory_order_relaxed);
  c.errors = counters_.errors.load(std::memory_order_relaxed);
  c.dropped_updates = counters_.dropped_updates.load(std::memory_order_relaxed);
  c.disconnected_slow_clients = counters_.disconnected_slow_clients.load(std::memory_order_relaxed);
  c.disconnected_long_lines = counters_.disconnected_long_lines.load(std::memory_order_relaxed);
  c.disconnected_idle = counters_.disconnected_idle.load(std::memory_order_relaxed);
  c.disconnected_stalled_requests = counters_.disconnected_stalled_requests.load(std::memory_order_relaxed);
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

  // Whoever may write the directory may replace the socket's name by a link to
  // any file of theirs choosing: refuse a directory open to everyone unless it
  // is sticky (then only the name's owner may rename or remove it).
  const std::string directory = directory_of(path);
  struct stat parent{};
  if (::stat(directory.c_str(), &parent) != 0) {
    throw InputError(path, "socket directory '" + directory + "': cannot stat: " + errno_text(errno));
  }
  if (!S_ISDIR(parent.st_mode)) throw InputError(path, "socket directory '" + directory + "' is not a directory");
  if ((parent.st_mode & S_IWOTH) != 0 && (parent.st_mode & S_ISVTX) == 0) {
    throw InputError(path, "socket directory '" + directory +
                               "' is writable by others and not sticky; refusing it (anyone could replace the "
                               "socket): use a directory travd owns, e.g. /run/travd (systemd RuntimeDirectory=)");
  }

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
  // bind() creates the file with 0777 & ~umask: with the umask set to the
  // complement of the mode, the file is born with exactly socket_mode, and no
  // later call names the path (a chmod after bind would follow whatever the
  // name points to by then). The previous umask is restored at once.
  const mode_t mode = static_cast<mode_t>(config_.socket_mode & 0777u);
  const mode_t previous_umask = ::umask(static_cast<mode_t>(~mode & 0777u));
  const int bound = ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  const int bind_errno = errno;
  ::umask(previous_umask);
  errno = bind_errno;
  if (bound != 0) fail("bind");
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
  // replace: a message can carry client bytes; an exception here would end the thread.
  return nlohmann::json{{"error", message}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void StatusServer::close_with_error(Client& client, std::string_view message) {
  if (client.close_after_flush || client.dead) return;
  // Past max_output_bytes by one short line at most: the client must be told.
  client.output += error_line(message);
  client.close_after_flush = true;
  client.input.clear();
  client.closing_progress = Clock::now();
}

void StatusServer::evict(Client& client) {
  counters_.clients_evicted.fetch_add(1, std::memory_order_relaxed);
  // Finish the line being sent (never cut a reply in two), drop the rest, then
  // say why, in one non-blocking send: the slot is needed now.
  std::size_t keep = client.output_sent;
  if (keep > 0 && client.output[keep - 1] != '\n') {
    const std::size_t newline = client.output.find('\n', keep);
    keep = newline == std::string::npos ? client.output.size() : newline + 1;
  }
  const std::string last = client.output.substr(client.output_sent, keep - client.output_sent) +
                           error_line("evicted: all " + std::to_string(config_.max_clients) +
                                      " status connections were taken and this one had been idle longest");
  [[maybe_unused]] const ssize_t sent = ::send(client.fd, last.data(), last.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  client.dead = true;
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
  if (client.close_after_flush) return;  // closing: no more answers
  if (client.pending() + line.size() > config_.max_output_bytes) {
    // A reply we owe does not fit: the client asks (pipelines) and does not
    // read. It gets the replies queued so far, then why it is cut off.
    counters_.disconnected_slow_clients.fetch_add(1, std::memory_order_relaxed);
    close_with_error(client, "replies not read: " + std::to_string(client.pending()) +
                                 " bytes of replies are waiting (limit " + std::to_string(config_.max_output_bytes) +
                                 "); closing");
    return;
  }
  client.output += line;
}

bool StatusServer::queue_watch_update(Client& client, const std::string& line) {
  if (client.pending() + line.size() > config_.max_output_bytes) {
    counters_.dropped_updates.fetch_add(1, std::memory_order_relaxed);
    if (++client.consecutive_dropped >= config_.max_consecutive_dropped_updates) {
      counters_.disconnected_slow_clients.fetch_add(1, std::memory_order_relaxed);
      close_with_error(client, "updates not read: " + std::to_string(client.consecutive_dropped) +
                                   " watch updates in a row did not fit; closing");
    }
    return false;
  }
  client.consecutive_dropped = 0;
  client.output += line;
  return true;
}

StatusRequest parse_status_request(std::string_view line, int min_watch_period_ms) {
  StatusRequest out;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_not_of(" \t") == std::string_view::npos) return out;  // blank keep-alive lines
  out.kind = StatusRequest::Kind::kInvalid;
  const nlohmann::json request = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded()) {
    out.error = "invalid JSON";
    return out;
  }
  if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
    out.error = "request must be an object with a string \"cmd\"";
    return out;
  }
  const std::string cmd = request["cmd"].get<std::string>();
  if (cmd == "status") {
    out.kind = StatusRequest::Kind::kStatus;
  } else if (cmd == "config") {
    out.kind = StatusRequest::Kind::kConfig;
  } else if (cmd == "watch") {
    out.watch_period_ms = kDefaultWatchPeriodMs;
    if (request.contains("period_ms")) {
      if (!request["period_ms"].is_number()) {
        out.error = "period_ms must be a number";
        return out;
      }
      const double requested = request["period_ms"].get<double>();
      out.watch_period_ms = static_cast<int>(std::clamp(requested, static_cast<double>(min_watch_period_ms),
                                                        static_cast<double>(kMaxWatchPeriodMs)));
    }
    out.kind = StatusRequest::Kind::kWatch;
  } else if (cmd == "snapshot") {
    out.kind = StatusRequest::Kind::kSnapshot;
  } else {
    // Echo a bounded prefix: the reply must not cost what the request did.
    const std::string_view shown = utf8_prefix(cmd, kMaxEchoedCmdBytes);
    const std::string shown_note =
        shown.size() < cmd.size() ? "...\" (" + std::to_string(cmd.size()) + " bytes)" : std::string("\"");
    out.error = "unknown cmd \"" + std::string(shown) + shown_note;
  }
  return out;
}

void StatusServer::handle_line(Client& client, std::string_view line) {
  const StatusRequest request = parse_status_request(line, config_.min_watch_period_ms);
  if (request.kind == StatusRequest::Kind::kBlank) return;
  counters_.requests.fetch_add(1, std::memory_order_relaxed);
  if (request.kind == StatusRequest::Kind::kInvalid) return queue_reply(client, error_line(request.error));
  if (request.kind == StatusRequest::Kind::kStatus) return queue_reply(client, status_line());
  if (request.kind == StatusRequest::Kind::kConfig) {
    return queue_reply(client, nlohmann::json{{"config", config_text_}}.dump() + "\n");
  }
  if (request.kind == StatusRequest::Kind::kWatch) {
    client.watch_period_ms = request.watch_period_ms;
    client.next_watch = Clock::now() + std::chrono::milliseconds(request.watch_period_ms);
    return queue_reply(client, status_line());
  }
  // kSnapshot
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
  queue_reply(client, reply.dump() + "\n");
}

void StatusServer::read_client(Client& client) {
  std::array<char, 4096> buffer{};
  for (;;) {
    const ssize_t got = ::read(client.fd, buffer.data(), buffer.size());
    if (got == 0) {
      // End of its requests (socat and shell pipes half-close after the last
      // line): the replies it is owed still go out, then the connection closes.
      client.input.clear();
      if (client.pending() == 0) {
        client.dead = true;
      } else {
        client.close_after_flush = true;
        client.closing_progress = Clock::now();
      }
      return;
    }
    if (got < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) client.dead = true;
      return;
    }
    const Clock::time_point now = Clock::now();
    if (client.input.empty()) client.partial_since = now;
    client.input.append(buffer.data(), static_cast<std::size_t>(got));
    std::size_t start = 0;
    for (std::size_t newline = client.input.find('\n'); newline != std::string::npos;
         newline = client.input.find('\n', start)) {
      if (newline - start > config_.max_request_bytes) break;
      client.last_request = now;
      handle_line(client, std::string_view(client.input).substr(start, newline - start));
      start = newline + 1;
      if (client.dead || client.close_after_flush) return;
    }
    client.input.erase(0, start);
    // What is left is one unfinished line: its clock starts with its first byte.
    if (start > 0) client.partial_since = now;
    const std::size_t partial = client.input.find('\n');
    if ((partial == std::string::npos ? client.input.size() : partial) > config_.max_request_bytes) {
      counters_.disconnected_long_lines.fetch_add(1, std::memory_order_relaxed);
      close_with_error(client, "request line too long");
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
    if (sent > 0) client.closing_progress = Clock::now();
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
    // Full: the newcomer is the operator as likely as anyone, so the slot goes
    // to it and the connection that has gone longest without asking leaves:
    // one already closing first (it is leaving anyway), then one that is not
    // watching (a watcher is being served; idle connections must not push an
    // operator's `travctl watch` out), a watcher last. Dead clients are
    // removed at the end of the round; they hold no slot.
    const auto rank = [](const Client& c) { return c.close_after_flush ? 0 : c.watch_period_ms <= 0 ? 1 : 2; };
    Client* victim = nullptr;
    int live = 0;
    for (const auto& client : clients_) {
      if (client->dead) continue;
      ++live;
      if (victim == nullptr || rank(*client) < rank(*victim) ||
          (rank(*client) == rank(*victim) && client->last_request < victim->last_request)) {
        victim = client.get();
      }
    }
    if (live >= config_.max_clients && victim != nullptr) evict(*victim);
    auto client = std::make_unique<Client>();
    client->fd = fd;
    client->last_request = Clock::now();
    clients_.push_back(std::move(client));
    counters_.clients_accepted.fetch_add(1, std::memory_order_relaxed);
  }
}

StatusServer::Clock::time_point StatusServer::next_deadline(const Client& client) const {
  const auto request_timeout = std::chrono::milliseconds(config_.request_timeout_ms);
  if (client.close_after_flush) return client.closing_progress + request_timeout;
  Clock::time_point deadline = Clock::time_point::max();
  if (!client.input.empty()) deadline = client.partial_since + request_timeout;
  if (client.watch_period_ms <= 0) {
    deadline = std::min(deadline, client.last_request + std::chrono::milliseconds(config_.idle_timeout_ms));
  } else {
    deadline = std::min(deadline, client.next_watch);
  }
  return deadline;
}

void StatusServer::enforce_timeouts(Clock::time_point now) {
  const auto request_timeout = std::chrono::milliseconds(config_.request_timeout_ms);
  for (auto& client : clients_) {
    if (client->dead) continue;
    if (client->close_after_flush) {
      // It was told; if it will not take the last lines, it goes without them.
      if (now - client->closing_progress >= request_timeout) client->dead = true;
      continue;
    }
    if (!client->input.empty() && now - client->partial_since >= request_timeout) {
      counters_.disconnected_stalled_requests.fetch_add(1, std::memory_order_relaxed);
      close_with_error(*client, "request timeout: a request line must end with a newline within " +
                                    seconds_text(config_.request_timeout_ms) + "; closing");
    } else if (client->watch_period_ms <= 0 &&
               now - client->last_request >= std::chrono::milliseconds(config_.idle_timeout_ms)) {
      counters_.disconnected_idle.fetch_add(1, std::memory_order_relaxed);
      close_with_error(*client, "idle timeout: no request for " + seconds_text(config_.idle_timeout_ms) + "; closing");
    }
  }
}

void StatusServer::run() {
  std::vector<pollfd> fds;
  for (;;) {
    const Clock::time_point now = Clock::now();
    int timeout_ms = kIdlePollMs;
    for (const auto& client : clients_) {
      const Clock::time_point deadline = next_deadline(*client);
      if (deadline - now >= std::chrono::milliseconds(kIdlePollMs)) continue;
      const auto until = std::chrono::ceil<std::chrono::milliseconds>(deadline - now).count();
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
    enforce_timeouts(after);
    std::optional<std::string> update;
    for (auto& client : clients_) {
      if (client->dead || client->close_after_flush || client->watch_period_ms <= 0 || client->next_watch > after) {
        continue;
      }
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
