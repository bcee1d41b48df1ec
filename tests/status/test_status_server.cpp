#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "status/status_server.hpp"

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device random;
    path = fs::temp_directory_path() / ("travd_status_" + std::to_string(random()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// A test client with deadlines, so a broken server fails the test instead of hanging it.
class Client {
 public:
  explicit Client(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~Client() {
    if (fd_ >= 0) ::close(fd_);
  }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  [[nodiscard]] bool connected() const { return connected_; }
  [[nodiscard]] int fd() const { return fd_; }

  bool send_raw(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }

  // Next line, or nullopt on close/timeout.
  std::optional<std::string> read_line(int timeout_ms = 2000) {
    const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) return std::nullopt;
      char chunk[65536];
      const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
      if (n <= 0) {
        closed_ = true;
        return std::nullopt;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  std::optional<nlohmann::json> request(const nlohmann::json& req, int timeout_ms = 2000) {
    if (!send_raw(req.dump() + "\n")) return std::nullopt;
    const auto line = read_line(timeout_ms);
    if (!line) return std::nullopt;
    return nlohmann::json::parse(*line);
  }

  // True when the server closed the connection within the timeout (draining data).
  bool closed_by_server(int timeout_ms = 2000) {
    const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!closed_ && Clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) closed_ = true;
    }
    return closed_;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
  std::string buffer_;
};

travd::StatusServerConfig config_in(const TempDir& dir) {
  travd::StatusServerConfig config;
  config.socket_path = (dir.path / "status.sock").string();
  return config;
}

// A fake daemon status: frame count published by a "pipeline" thread through
// PublishedSnapshot, exactly as the daemon is meant to.
struct FakeDaemon {
  travd::PublishedSnapshot<nlohmann::json> published;
  void publish_frame(int frame, std::size_t padding_bytes = 0) {
    published.publish(std::make_shared<const nlohmann::json>(
        nlohmann::json{{"frames", frame}, {"padding", std::string(padding_bytes, 'x')}}));
  }
  travd::StatusServer::StatusProvider provider() {
    return [this] {
      const auto latest = published.latest();
      return latest ? *latest : nlohmann::json::object();
    };
  }
};

}  // namespace

TEST_CASE("status request returns the provider's document plus socket counters", "[status]") {
  TempDir dir;
  FakeDaemon daemon;
  daemon.publish_frame(41);
  travd::StatusServer server(config_in(dir));
  server.set_status_provider(daemon.provider());
  server.start();

  Client client(server.config().socket_path);
  REQUIRE(client.connected());
  auto reply = client.request({{"cmd", "status"}});
  REQUIRE(reply);
  CHECK((*reply)["frames"] == 41);
  REQUIRE(reply->contains("status_socket"));
  CHECK((*reply)["status_socket"]["clients"] == 1);
  CHECK((*reply)["status_socket"]["requests"] == 1);

  daemon.publish_frame(42);
  reply = client.request({{"cmd", "status"}});
  REQUIRE(reply);
  CHECK((*reply)["frames"] == 42);
  CHECK((*reply)["status_socket"]["requests"] == 2);
}

TEST_CASE("config request returns the effective config text", "[status]") {
  TempDir dir;
  travd::StatusServer server(config_in(dir));
  server.set_config_text("[grid]\ncell_m = 0.04\n");
  server.start();
  Client client(server.config().socket_path);
  const auto reply = client.request({{"cmd", "config"}});
  REQUIRE(reply);
  CHECK((*reply)["config"] == "[grid]\ncell_m = 0.04\n");
}

TEST_CASE("invalid JSON and unknown commands get an error and the connection stays usable", "[status]") {
  TempDir dir;
  FakeDaemon daemon;
  daemon.publish_frame(7);
  travd::StatusServer server(config_in(dir));
  server.set_status_provider(daemon.provider());
  server.start();
  Client client(server.config().socket_path);

  REQUIRE(client.send_raw("{not json\n"));
  auto line = client.read_line();
  REQUIRE(line);
  auto reply = nlohmann::json::parse(*line);
  CHECK(reply.contains("error"));

  reply = *client.request({{"cmd", "reboot"}});
  REQUIRE(reply.contains("error"));
  CHECK(reply["error"].get<std::string>().find("reboot") != std::string::npos);

  reply = *client.request(nlohmann::json::array({1, 2}));
  CHECK(reply.contains("error"));

  reply = *client.request({{"cmd", "status"}});
  CHECK(reply["frames"] == 7);
  CHECK(reply["status_socket"]["errors"] == 3);
  CHECK(server.counters().errors == 3);
}

TEST_CASE("request lines parse without a socket", "[status]") {
  using Kind = travd::StatusRequest::Kind;
  const auto parse = [](std::string_view line) { return travd::parse_status_request(line, 10); };
  CHECK(parse("").kind == Kind::kBlank);
  CHECK(parse(" \t\r").kind == Kind::kBlank);
  CHECK(parse("{\"cmd\":\"status\"}\r").kind == Kind::kStatus);
  CHECK(parse("{\"cmd\":\"config\"}").kind == Kind::kConfig);
  CHECK(parse("{\"cmd\":\"snapshot\"}").kind == Kind::kSnapshot);

  const travd::StatusRequest watch_default = parse("{\"cmd\":\"watch\"}");
  CHECK(watch_default.kind == Kind::kWatch);
  CHECK(watch_default.watch_period_ms == 1000);
  CHECK(parse("{\"cmd\":\"watch\",\"period_ms\":1}").watch_period_ms == 10);
  CHECK(parse("{\"cmd\":\"watch\",\"period_ms\":1e300}").watch_period_ms == 60000);
  CHECK(parse("{\"cmd\":\"watch\",\"period_ms\":250.7}").watch_period_ms == 250);

  const travd::StatusRequest bad_period = parse("{\"cmd\":\"watch\",\"period_ms\":\"5\"}");
  CHECK(bad_period.kind == Kind::kInvalid);
  CHECK(bad_period.error == "period_ms must be a number");
  CHECK(parse("{\"cmd\":").error == "invalid JSON");
  CHECK(parse("\"cmd\\xff\"").kind == Kind::kInvalid);
  CHECK(parse("{\"cmd\":3}").error == "request must be an object with a string \"cmd\"");
  CHECK(parse("[{\"cmd\":\"status\"}]").kind == Kind::kInvalid);

  // An unknown cmd is echoed cut at a character boundary, with its length.
  const std::string long_cmd(30, 'x');
  std::string accented;
  for (int i = 0; i < 40; ++i) accented += "\xc3\xa9";  // e-acute, 2 bytes each: 80 bytes
  CHECK(parse("{\"cmd\":\"" + long_cmd + "\"}").error == "unknown cmd \"" + long_cmd + "\"");
  const travd::StatusRequest cut = parse("{\"cmd\":\"" + accented + "\"}");
  CHECK(cut.error == "unknown cmd \"" + accented.substr(0, travd::kMaxEchoedCmdBytes) + "...\" (80 bytes)");
}

TEST_CASE("25 concurrent clients all get answers", "[status]") {
  TempDir dir;
  FakeDaemon daemon;
  daemon.publish_frame(3);
  auto config = config_in(dir);
  config.max_clients = 32;
  travd::StatusServer server(config);
  server.set_status_provider(daemon.provider());
  server.start();

  constexpr int kClients = 25;
  std::atomic<int> answered{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&] {
      Client client(server.config().socket_path);
      if (!client.connected()) return;
      for (int k = 0; k < 4; ++k) {
        const auto reply = client.request({{"cmd", "status"}});
        if (!reply || (*reply)["frames"] != 3) return;
      }
      answered.fetch_add(1);
    });
  }
  for (auto& t : threads) t.join();
  CHECK(answered.load() == kClients);
  CHECK(server.counters().requests == 4u * kClients);
  CHECK(server.counters().clients_accepted == kClients);
}

TEST_CASE("a watching client that never reads does not stall others and is eventually disconnected",
          "[status]") {
  TempDir dir;
  FakeDaemon daemon;
  daemon.publish_frame(1, 16 * 1024);  // 16 KiB per update fills buffers fast
  auto config = config_in(dir);
  config.max_output_bytes = 64 * 1024;
  config.min_watch_period_ms = 1;
  config.max_consecutive_dropped_updates = 4;
  travd::StatusServer server(config);
  server.set_status_provider(daemon.provider());
  server.start();

  Client hog(config.socket_path);
  int small_buffer = 4096;
  ::setsockopt(hog.fd(), SOL_SOCKET, SO_RCVBUF, &small_buffer, sizeof(small_buffer));
  REQUIRE(hog.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 1}}.dump() + "\n"));

  Client other(config.socket_path);
  for (int i = 0; i < 10; ++i) {
    const auto start = Clock::now();
    const auto reply = other.request({{"cmd", "status"}}, 1000);
    const auto elapsed = Clock::now() - start;
    REQUIRE(reply);
    // A blocked server would not answer at all; 500 ms leaves room for a loaded machine.
    CHECK(elapsed < std::chrono::milliseconds(500));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  REQUIRE(hog.closed_by_server(3000));
  const auto counters = server.counters();
  CHECK(counters.dropped_updates >= 4u);
  CHECK(counters.disconnected_slow_clients == 1u);
  CHECK(other.request({{"cmd", "status"}}));
}

TEST_CASE("a watching client that reads gets periodic updates", "[status]") {
  TempDir dir;
  std::atomic<int> calls{0};
  travd::StatusServer server(config_in(dir));
  server.set_status_provider([&] { return nlohmann::json{{"call", calls.fetch_add(1)}}; });
  server.start();
  Client client(server.config().socket_path);
  REQUIRE(client.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 20}}.dump() + "\n"));
  const auto start = Clock::now();
  int previous = -1;
  for (int i = 0; i < 5; ++i) {
    const auto line = client.read_line(1000);
    REQUIRE(line);
    const int call = nlohmann::json::parse(*line)["call"].get<int>();
    CHECK(call > previous);
    previous = call;
  }
  const auto elapsed = Clock::now() - start;
  CHECK(elapsed >= std::chrono::milliseconds(4 * 20 - 5));  // first update is immediate
  // Updates on the 1 s idle poll instead of the period would take 4 s; 3 s
  // leaves a loaded machine room and still tells the two apart.
  CHECK(elapsed < std::chrono::milliseconds(3000));
}

TEST_CASE("an over-long request line gets an error and the connection is closed", "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.max_request_bytes = 1024;
  travd::StatusServer server(config);
  server.start();
  Client client(config.socket_path);
  REQUIRE(client.send_raw(std::string(4096, 'a')));  // no newline: the limit must trip anyway
  const auto line = client.read_line();
  REQUIRE(line);
  CHECK(nlohmann::json::parse(*line)["error"] == "request line too long");
  CHECK(client.closed_by_server());
  CHECK(server.counters().disconnected_long_lines == 1u);

  Client fine(config.socket_path);
  const std::string at_limit = R"({"cmd":"config","pad":")" + std::string(900, 'p') + "\"}\n";
  REQUIRE(fine.send_raw(at_limit));
  const auto reply = fine.read_line();
  REQUIRE(reply);
  CHECK(nlohmann::json::parse(*reply).contains("config"));
}

// Waits (bounded) until the server has accepted `count` connections in all.
bool accepted_at_least(const travd::StatusServer& server, std::uint64_t count, int timeout_ms = 5000) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (server.counters().clients_accepted < count) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

TEST_CASE("when every slot is taken the operator still gets in: the longest-idle connection is evicted",
          "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.max_clients = 3;
  travd::StatusServer server(config);
  server.start();
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < 3; ++i) {
    clients.push_back(std::make_unique<Client>(config.socket_path));
    REQUIRE(clients.back()->request({{"cmd", "config"}}));  // in this order: 0 is the longest idle
  }
  REQUIRE(clients[1]->request({{"cmd", "config"}}));

  Client operator_client(config.socket_path);
  const auto reply = operator_client.request({{"cmd", "config"}});
  REQUIRE(reply);
  CHECK(reply->contains("config"));
  const auto line = clients[0]->read_line();
  REQUIRE(line);
  CHECK_THAT(nlohmann::json::parse(*line)["error"].get<std::string>(), Catch::StartsWith("evicted:"));
  CHECK(clients[0]->closed_by_server());
  CHECK(clients[1]->request({{"cmd", "config"}}));
  CHECK(clients[2]->request({{"cmd", "config"}}));
  CHECK(server.counters().clients_evicted == 1u);
  CHECK(server.counters().clients == 3u);
}

TEST_CASE("idle connections do not push a watcher out; watchers go only when all are watching", "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.max_clients = 2;
  travd::StatusServer server(config);
  server.start();
  Client watcher(config.socket_path);  // the oldest: first to go if idleness alone decided
  REQUIRE(watcher.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 60000}}.dump() + "\n"));
  REQUIRE(watcher.read_line());
  Client idle(config.socket_path);
  REQUIRE(idle.request({{"cmd", "config"}}));
  Client newcomer(config.socket_path);
  REQUIRE(newcomer.request({{"cmd", "config"}}));
  const auto line = idle.read_line();
  REQUIRE(line);
  CHECK_THAT(nlohmann::json::parse(*line)["error"].get<std::string>(), Catch::StartsWith("evicted:"));
  CHECK(idle.closed_by_server());
  CHECK(watcher.request({{"cmd", "config"}}));  // still served

  // Now both are watchers: the one idle longest goes.
  REQUIRE(newcomer.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 60000}}.dump() + "\n"));
  REQUIRE(newcomer.read_line());
  Client third(config.socket_path);
  REQUIRE(third.request({{"cmd", "config"}}));
  const auto evicted = watcher.read_line();
  REQUIRE(evicted);
  CHECK_THAT(nlohmann::json::parse(*evicted)["error"].get<std::string>(), Catch::StartsWith("evicted:"));
  CHECK(server.counters().clients_evicted == 2u);
}

TEST_CASE("16 silent connections do not lock the operator out", "[status]") {
  TempDir dir;
  const auto config = config_in(dir);  // default max_clients = 16
  travd::StatusServer server(config);
  server.start();
  std::vector<std::unique_ptr<Client>> hogs;
  for (int i = 0; i < config.max_clients; ++i) hogs.push_back(std::make_unique<Client>(config.socket_path));
  REQUIRE(accepted_at_least(server, static_cast<std::uint64_t>(config.max_clients)));
  Client operator_client(config.socket_path);
  const auto reply = operator_client.request({{"cmd", "status"}});
  REQUIRE(reply);
  CHECK_FALSE(reply->contains("error"));
  CHECK((*reply)["status_socket"]["clients_evicted"] == 1);
}

TEST_CASE("a connection that asks nothing for idle_timeout_ms is told and closed; a watcher is not", "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.idle_timeout_ms = 300;
  travd::StatusServer server(config);
  server.start();

  Client idle(config.socket_path);
  REQUIRE(idle.request({{"cmd", "config"}}));
  const auto asked = Clock::now();
  const auto line = idle.read_line(10000);
  REQUIRE(line);
  CHECK(Clock::now() - asked >= std::chrono::milliseconds(250));  // not before its time
  CHECK_THAT(nlohmann::json::parse(*line)["error"].get<std::string>(), Catch::StartsWith("idle timeout"));
  CHECK(idle.closed_by_server());
  CHECK(server.counters().disconnected_idle == 1u);

  // A watcher sends nothing after its watch request, and is being served.
  Client watcher(config.socket_path);
  REQUIRE(watcher.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 50}}.dump() + "\n"));
  const auto until = Clock::now() + std::chrono::milliseconds(3 * config.idle_timeout_ms);
  int updates = 0;
  while (Clock::now() < until) {
    const auto update = watcher.read_line(5000);
    REQUIRE(update);
    REQUIRE_FALSE(nlohmann::json::parse(*update).contains("error"));
    ++updates;
  }
  CHECK(updates >= 2);
  CHECK(server.counters().disconnected_idle == 1u);
}

TEST_CASE("a request line dripped one byte at a time is cut off after request_timeout_ms", "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.request_timeout_ms = 300;
  travd::StatusServer server(config);
  server.start();
  Client drip(config.socket_path);
  // One byte every 50 ms: each byte is activity, but the line never ends, so
  // the clock must run from its first byte, not from the last one.
  const std::string request = R"({"cmd":"status",                                                          )";
  std::optional<std::string> line;
  const auto first_byte = Clock::now();
  for (std::size_t i = 0; i < request.size() && !line; ++i) {
    if (!drip.send_raw(request.substr(i, 1))) break;  // closed
    line = drip.read_line(50);
  }
  if (!line) line = drip.read_line(5000);
  REQUIRE(line);
  CHECK(Clock::now() - first_byte >= std::chrono::milliseconds(250));
  CHECK_THAT(nlohmann::json::parse(*line)["error"].get<std::string>(), Catch::StartsWith("request timeout"));
  CHECK(drip.closed_by_server());
  CHECK(server.counters().disconnected_stalled_requests == 1u);
}

TEST_CASE("a client pipelining requests without reading gets an error line before it is cut off", "[status]") {
  TempDir dir;
  FakeDaemon daemon;
  daemon.publish_frame(5, 1024);
  auto config = config_in(dir);
  config.max_output_bytes = 16 * 1024;
  travd::StatusServer server(config);
  server.set_status_provider(daemon.provider());
  server.start();
  Client pipeliner(config.socket_path);
  std::string requests;
  for (int i = 0; i < 2000; ++i) requests += R"({"cmd":"status"})" "\n";  // 34 kB: fits the socket buffers
  REQUIRE(pipeliner.send_raw(requests));
  int replies = 0;
  std::string last;
  while (const auto line = pipeliner.read_line(5000)) {
    last = *line;
    if (nlohmann::json::parse(*line).contains("frames")) ++replies;
  }
  INFO(replies << " replies, then: " << last);
  CHECK(replies > 0);
  CHECK(replies < 2000);
  CHECK_THAT(nlohmann::json::parse(last)["error"].get<std::string>(), Catch::StartsWith("replies not read"));
  CHECK(pipeliner.closed_by_server());
  CHECK(server.counters().disconnected_slow_clients == 1u);
}

TEST_CASE("an unknown command name is echoed cut short, at a character boundary", "[status]") {
  TempDir dir;
  travd::StatusServer server(config_in(dir));
  server.start();
  Client client(server.config().socket_path);
  const std::string huge(60000, 'x');
  auto reply = client.request({{"cmd", huge}});
  REQUIRE(reply);
  const std::string error = (*reply)["error"].get<std::string>();
  CHECK(error.size() < travd::kMaxEchoedCmdBytes + 64);
  CHECK_THAT(error, Catch::Contains("60000 bytes"));

  // 1 + 2 * 100 bytes: byte 64 falls inside a two-byte character.
  std::string accented = "a";
  for (int i = 0; i < 100; ++i) accented += "\xc3\xa9";
  reply = client.request({{"cmd", accented}});
  REQUIRE(reply);
  const std::string cut = (*reply)["error"].get<std::string>();
  CHECK_THAT(cut, Catch::Contains("\"a\xc3\xa9"));
  CHECK_THAT(cut, Catch::Contains("201 bytes"));
  CHECK(client.request({{"cmd", "config"}}));  // the server thread lives on
}

TEST_CASE("socket file has the configured mode, whatever the process umask", "[status]") {
  TempDir dir;
  // A umask that would strip the group bits must not matter, and must be left as it was.
  const mode_t previous = ::umask(0077);
  for (const unsigned mode : {0660u, 0600u, 0666u}) {
    auto config = config_in(dir);
    config.socket_mode = mode;
    travd::StatusServer server(config);
    server.start();
    struct stat info{};
    REQUIRE(::lstat(config.socket_path.c_str(), &info) == 0);
    CHECK(S_ISSOCK(info.st_mode));
    CHECK((info.st_mode & 0777u) == mode);
    server.stop();
    CHECK_FALSE(fs::exists(config.socket_path));
  }
  CHECK(::umask(previous) == 0077);
}

TEST_CASE("a socket directory others may write is refused unless sticky", "[status]") {
  TempDir dir;
  const auto config = config_in(dir);
  REQUIRE(::chmod(dir.path.c_str(), 0777) == 0);
  travd::StatusServer open_dir(config);
  CHECK_THROWS_WITH(open_dir.start(), Catch::Contains(dir.path.string()) && Catch::Contains("writable by others"));
  CHECK_FALSE(open_dir.running());
  CHECK_FALSE(fs::exists(config.socket_path));

  REQUIRE(::chmod(dir.path.c_str(), 01777) == 0);  // like /tmp: only a name's owner may replace it
  travd::StatusServer sticky_dir(config);
  REQUIRE_NOTHROW(sticky_dir.start());
  Client client(config.socket_path);
  CHECK(client.request({{"cmd", "config"}}));
}

TEST_CASE("a symlink renamed over the socket path never gets its target's mode changed", "[status]") {
  // The attack of issue 11: a process that can write the socket's directory
  // renames a symlink to its victim file over the socket's name while travd
  // starts; a chmod by path after bind then changes the victim's mode. start()
  // may fail here (the name is taken), but the victim must keep its mode.
  TempDir dir;
  auto config = config_in(dir);
  config.socket_mode = 0666;
  const fs::path victim = dir.path / "victim";
  std::ofstream(victim) << "secret";
  REQUIRE(::chmod(victim.c_str(), 0600) == 0);
  const fs::path link = dir.path / "link.tmp";
  std::atomic<bool> stop{false};
  std::thread attacker([&] {
    while (!stop.load()) {
      ::unlink(link.c_str());
      if (::symlink(victim.c_str(), link.c_str()) == 0) ::rename(link.c_str(), config.socket_path.c_str());
      ::unlink(config.socket_path.c_str());
    }
  });
  int started = 0;
  int tries = 0;
  // 5000 tries (the old chmod lost in most runs of 1000), cut to 2 s on a slow
  // (sanitized, loaded) build after at least 500.
  const auto until = Clock::now() + std::chrono::seconds(2);
  for (; tries < 5000 && (tries < 500 || Clock::now() < until); ++tries) {
    travd::StatusServer server(config);
    try {
      server.start();
      ++started;
    } catch (const travd::InputError&) {
    }
    server.stop();
  }
  stop.store(true);
  attacker.join();
  WARN(started << " of " << tries << " starts succeeded against the attacker");
  struct stat info{};
  REQUIRE(::stat(victim.c_str(), &info) == 0);
  CHECK((info.st_mode & 0777u) == 0600u);
}

TEST_CASE("a stale socket file is replaced", "[status]") {
  TempDir dir;
  const auto config = config_in(dir);
  {
    // Leave a bound socket file behind with nobody listening, as a crashed daemon does.
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, config.socket_path.c_str(), config.socket_path.size() + 1);
    REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0);
    ::close(fd);
  }
  REQUIRE(fs::is_socket(config.socket_path));
  travd::StatusServer server(config);
  REQUIRE_NOTHROW(server.start());
  Client client(config.socket_path);
  CHECK(client.request({{"cmd", "config"}}));
}

TEST_CASE("a non-socket file at the path is refused with the path in the message", "[status]") {
  TempDir dir;
  const auto config = config_in(dir);
  std::ofstream(config.socket_path) << "precious";
  travd::StatusServer server(config);
  CHECK_THROWS_WITH(server.start(), Catch::Contains(config.socket_path) && Catch::Contains("not a socket"));
  CHECK_FALSE(server.running());
  std::ifstream kept(config.socket_path);
  std::string content;
  kept >> content;
  CHECK(content == "precious");
}

TEST_CASE("start errors name the path and the errno text", "[status]") {
  TempDir dir;
  auto config = config_in(dir);
  config.socket_path = (dir.path / "missing_dir" / "status.sock").string();
  travd::StatusServer server(config);
  CHECK_THROWS_WITH(server.start(), Catch::Contains(config.socket_path) && Catch::Contains("errno"));
}

TEST_CASE("stop() returns quickly even with clients and watchers connected", "[status]") {
  TempDir dir;
  travd::StatusServer server(config_in(dir));
  server.start();
  Client idle(server.config().socket_path);
  Client watcher(server.config().socket_path);
  REQUIRE(watcher.send_raw(nlohmann::json{{"cmd", "watch"}, {"period_ms", 50000}}.dump() + "\n"));
  REQUIRE(watcher.read_line());
  const auto start = Clock::now();
  server.stop();
  // The wake-up pipe ends the poll at once; without it the thread would sleep
  // out its 1 s idle poll. 500 ms leaves room for a loaded machine.
  CHECK(Clock::now() - start < std::chrono::milliseconds(500));
  CHECK_FALSE(server.running());
  CHECK(watcher.closed_by_server(500));
}

TEST_CASE("snapshot round trip carries every cell state", "[status]") {
  TempDir dir;
  travd::PublishedSnapshot<travd::CellStateSnapshot> published;
  travd::StatusServer server(config_in(dir));
  server.set_snapshot_provider([&]() -> std::optional<travd::CellStateSnapshot> {
    const auto latest = published.latest();
    if (!latest) return std::nullopt;
    return *latest;
  });
  server.start();
  Client client(server.config().socket_path);

  auto reply = client.request({{"cmd", "snapshot"}});
  REQUIRE(reply);
  CHECK(reply->contains("error"));  // nothing published yet

  travd::CellStateSnapshot snapshot;
  snapshot.width_cells = 7;  // odd sizes exercise base64 padding
  snapshot.height_cells = 5;
  for (int i = 0; i < 35; ++i) snapshot.cell_states.push_back(static_cast<std::uint8_t>((i * 7 + i / 3) % 4));
  snapshot.extra = {{"cell_m", 0.04}};
  published.publish(std::make_shared<const travd::CellStateSnapshot>(snapshot));

  reply = client.request({{"cmd", "snapshot"}});
  REQUIRE(reply);
  CHECK((*reply)["width"] == 7);
  CHECK((*reply)["height"] == 5);
  CHECK((*reply)["cell_m"] == 0.04);
  const auto cells = travd::decode_base64((*reply)["cells"].get<std::string>());
  REQUIRE(cells);
  CHECK(*cells == snapshot.cell_states);
}

TEST_CASE("base64 matches RFC 4648 test vectors and rejects garbage", "[status]") {
  const auto encode = [](const std::string& s) {
    return travd::encode_base64(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  };
  CHECK(encode("") == "");
  CHECK(encode("f") == "Zg==");
  CHECK(encode("fo") == "Zm8=");
  CHECK(encode("foo") == "Zm9v");
  CHECK(encode("foobar") == "Zm9vYmFy");
  const auto decoded = travd::decode_base64("Zm9vYg==");
  REQUIRE(decoded);
  CHECK(std::string(decoded->begin(), decoded->end()) == "foob");
  CHECK_FALSE(travd::decode_base64("Zm9"));
  CHECK_FALSE(travd::decode_base64("Zm9*"));
}

TEST_CASE("a client that half-closes after its request still gets the reply (socat, shell pipes)", "[status]") {
  TempDir dir;
  travd::StatusServer server(config_in(dir));
  server.set_config_text("x = 1\n");
  server.start();
  for (int i = 0; i < 20; ++i) {
    Client client(server.config().socket_path);
    REQUIRE(client.send_raw(R"({"cmd":"config"})" "\n"));
    REQUIRE(::shutdown(client.fd(), SHUT_WR) == 0);  // what socat does at the end of its input
    const auto line = client.read_line();
    REQUIRE(line);
    CHECK(nlohmann::json::parse(*line)["config"] == "x = 1\n");
    CHECK(client.closed_by_server());
  }
}
