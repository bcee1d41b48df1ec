// travctl's side of the status socket (protocol in src/status/status_server.hpp):
// one connection, one JSON request line out, one JSON reply line in.
//
// Contract: every failure to reach the daemon or to get a well-formed reply
// (no socket, refused, closed, invalid JSON, an {"error": ...} reply) throws
// Unreachable, naming the socket path; travctl exits 2 on it.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace travctl {

struct Unreachable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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

  // One reply line parsed; an error reply throws too (unless allow_error),
  // so every command reports it alike.
  nlohmann::json read_reply(bool allow_error = false) {
    for (;;) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        const std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        nlohmann::json reply = nlohmann::json::parse(line, nullptr, false);
        if (reply.is_discarded()) fail("daemon sent invalid JSON");
        if (!allow_error && reply.is_object() && reply.contains("error")) fail("travd answered: " + reply["error"].dump());
        return reply;
      }
      std::array<char, 65536> chunk{};
      const ssize_t n = ::read(fd_, chunk.data(), chunk.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail("connection closed by daemon");
      buffer_.append(chunk.data(), static_cast<std::size_t>(n));
    }
  }

  nlohmann::json ask(const nlohmann::json& request, bool allow_error = false) {
    send_line(request);
    return read_reply(allow_error);
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw Unreachable("travd status socket " + path_ + ": " + why);
  }
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
};

}  // namespace travctl
