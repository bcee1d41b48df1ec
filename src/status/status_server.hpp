// Field-diagnostics status socket: a Unix stream socket on which travctl (or
// `socat - UNIX:/run/travd/status.sock`) asks the running daemon what it is
// doing, without touching the real-time pipeline.
//
// Real-time contract (why the providers look the way they do):
//  - The server runs its own thread. The pipeline never calls into the server
//    and never waits for it. Instead the pipeline PUBLISHES: after a frame it
//    builds an immutable snapshot (e.g. a std::string of JSON, or a vector of
//    cell states) and swaps it into a PublishedSnapshot<T> (one atomic
//    shared_ptr exchange, no lock shared with the server thread).
//  - The providers given to the server run ONLY on the server thread and must
//    only read published snapshots (PublishedSnapshot::latest()) plus
//    atomics; they must never lock a mutex that the pipeline holds per frame.
//    Whatever they cost (JSON building, base64) is paid by the server thread.
//  - Providers and the config text are set before start(); they are not
//    changed while the server runs.
//  - A client can never stall the server or anyone else: every socket is
//    non-blocking, each client has a bounded output buffer, watch updates that
//    do not fit are dropped (counted) and a client whose buffer stays full is
//    disconnected (counted). Request lines longer than max_request_bytes get an
//    error line and the connection is closed.
//  - A client can never lock the operator out (a hostile or broken process on
//    the same host holding every slot): a connection that sends no request for
//    idle_timeout_ms (watchers excepted: they are being served), or leaves a
//    request line unfinished for request_timeout_ms (one byte every so often),
//    gets an error line and is closed; and when all max_clients slots are
//    taken a new connection is still served: the connection that has gone
//    longest without sending a request (a watcher only when all are
//    watching) is evicted with an error line. Every
//    disconnection the client did not ask for is preceded by an error line
//    (best effort: a client that does not read may never see it) and
//    counted.
//
// The socket file (start()): its directory must not be writable by others
// unless it has the sticky bit (else anyone could rename another file over
// the socket's name, and whatever travd then does to that name hits their
// file). The mode is applied by bind() itself (the umask is set to the
// complement of socket_mode around it), never by a chmod of the path
// afterwards: between bind and chmod a path can be made to point elsewhere.
// umask is per process, so start() must run before any thread that creates
// files (the daemon starts it before its pipeline threads; the sensor threads
// running then create none).
//
// Protocol (newline-delimited JSON; every request is one JSON object on one
// line, every reply is one compact JSON object on one line):
//   {"cmd":"status"}                 -> the status document: the status
//                                       provider's object plus a
//                                       "status_socket" object with this
//                                       server's counters (see
//                                       StatusSocketCounters, same key names).
//   {"cmd":"config"}                 -> {"config":"<effective config text>"}
//   {"cmd":"watch","period_ms":N}    -> the status document now and then every
//                                       N ms (clamped to [min_watch_period_ms,
//                                       60000]; default 1000) until the client
//                                       closes. A new watch replaces the old.
//   {"cmd":"snapshot"}               -> {"width":W,"height":H,"cells":"<b64>"}
//                                       where cells decodes to W*H bytes, one
//                                       cell state per byte (values of
//                                       TRAVD_SHM_STATE_*: 0 unobserved,
//                                       1 unknown, 2 traversable, 3 non-
//                                       traversable), row-major, row 0 = lowest
//                                       map y (as in travd_shm.h), plus any
//                                       extra keys the provider sets.
//   anything else / invalid JSON     -> {"error":"..."}; the connection stays
//                                       usable. An unknown cmd is echoed back
//                                       cut to kMaxEchoedCmdBytes.
//   All max_clients slots taken      -> the longest-idle connection (one not
//                                       watching, if there is one) gets
//                                       {"error":"evicted: ..."} and is closed;
//                                       the new one is served.
//   Request line > max_request_bytes -> {"error":"request line too long"} then
//                                       close.
//   No request for idle_timeout_ms   -> {"error":"idle timeout: ..."} then close
//                                       (not while watching).
//   Request line unfinished after
//   request_timeout_ms               -> {"error":"request timeout: ..."} then
//                                       close.
//   Replies not read (a reply does
//   not fit max_output_bytes)        -> {"error":"replies not read: ..."} after
//                                       the replies already queued, then close.
//   A closing connection that reads nothing for request_timeout_ms is dropped.
//   A client that half-closes (shutdown(SHUT_WR), as socat does at the end of
//   its input) gets the replies to the requests it sent, then the close.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace travd {

// One immutable value handed from a producer thread (the pipeline) to readers
// (the status server) without a shared lock. publish() is one atomic
// exchange; the previous value is returned so a real-time caller can choose
// where it is destroyed (a reader may still hold it, then the reader frees it).
template <typename T>
class PublishedSnapshot {
 public:
  std::shared_ptr<const T> publish(std::shared_ptr<const T> value) {
    return slot_.exchange(std::move(value), std::memory_order_acq_rel);
  }
  [[nodiscard]] std::shared_ptr<const T> latest() const { return slot_.load(std::memory_order_acquire); }

 private:
  std::atomic<std::shared_ptr<const T>> slot_;
};

// The map window the "snapshot" request returns (see protocol above).
struct CellStateSnapshot {
  int width_cells = 0;
  int height_cells = 0;
  std::vector<std::uint8_t> cell_states;  // width_cells * height_cells, row 0 = lowest y
  nlohmann::json extra = nlohmann::json::object();  // e.g. cell_m, origin_x_m
};

// The [status] table of the config file is this struct (src/config):
// socket_path, socket_mode, max_clients; the members after them are not
// config keys, and [status] enabled is the daemon's (whether it serves).
struct StatusServerConfig {
  std::string socket_path = "/run/travd/status.sock";
  unsigned socket_mode = 0660;  // permission bits applied to the socket file
  int max_clients = 16;
  std::size_t max_request_bytes = 64 * 1024;
  std::size_t max_output_bytes = 256 * 1024;  // per client
  int min_watch_period_ms = 10;
  // A watching client whose output buffer was full for this many updates in a
  // row is disconnected: it is not reading, so it is not watching.
  int max_consecutive_dropped_updates = 8;
  // A connection that sends no request for this long is closed (a watcher
  // is exempt). travctl connects, asks and closes within milliseconds; a
  // person typing into socat has a minute.
  int idle_timeout_ms = 60'000;
  // A request line must be complete this long after its first byte, and a
  // connection being closed must take its last lines within this long.
  int request_timeout_ms = 5'000;
};

// Longest unknown command name echoed back in an error reply.
inline constexpr std::size_t kMaxEchoedCmdBytes = 64;

// One request line, parsed: what handle_line() answers, separated from the
// socket so it can be tested and fuzzed alone. Pure; never throws on any bytes
// (invalid JSON and invalid UTF-8 are kInvalid).
struct StatusRequest {
  // kBlank: an empty or all-blank line (a keep-alive, not counted as a
  // request); kInvalid: answered with {"error": error}.
  enum class Kind : std::uint8_t { kBlank, kInvalid, kStatus, kConfig, kWatch, kSnapshot };
  Kind kind = Kind::kBlank;
  std::string error;        // kInvalid only; holds at most kMaxEchoedCmdBytes of the client's cmd
  int watch_period_ms = 0;  // kWatch only: clamped to [min_watch_period_ms, 60000]
};
// line: without its '\n' (a trailing '\r' is dropped).
StatusRequest parse_status_request(std::string_view line, int min_watch_period_ms);

struct StatusSocketCounters {
  std::uint64_t clients = 0;           // connected now
  std::uint64_t clients_accepted = 0;  // since start
  std::uint64_t clients_evicted = 0;   // longest-idle connections closed to make room for a new one
  std::uint64_t requests = 0;
  std::uint64_t errors = 0;            // error replies sent
  std::uint64_t dropped_updates = 0;   // watch updates that did not fit a client buffer
  std::uint64_t disconnected_slow_clients = 0;  // not reading their replies or updates
  std::uint64_t disconnected_long_lines = 0;
  std::uint64_t disconnected_idle = 0;              // no request for idle_timeout_ms
  std::uint64_t disconnected_stalled_requests = 0;  // request line unfinished after request_timeout_ms
};
nlohmann::json to_json(const StatusSocketCounters& counters);

class StatusServer {
 public:
  using StatusProvider = std::function<nlohmann::json()>;
  using SnapshotProvider = std::function<std::optional<CellStateSnapshot>()>;

  explicit StatusServer(StatusServerConfig config);
  ~StatusServer();
  StatusServer(const StatusServer&) = delete;
  StatusServer& operator=(const StatusServer&) = delete;

  void set_status_provider(StatusProvider provider);
  void set_snapshot_provider(SnapshotProvider provider);
  void set_config_text(std::string text);

  // Binds the socket (replacing a stale socket file, refusing any other kind
  // of file, and a directory others may write without the sticky bit) with
  // socket_mode, and starts the server thread. Throws InputError naming the
  // path and the errno text on failure; no thread is left running then.
  void start();
  // Wakes the thread, closes every client, removes the socket file, joins.
  // Idempotent; returns within a poll wake-up (well under 100 ms).
  void stop();

  [[nodiscard]] bool running() const { return thread_.joinable(); }
  [[nodiscard]] StatusSocketCounters counters() const;
  [[nodiscard]] const StatusServerConfig& config() const { return config_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Client;
  void run();
  void accept_clients();
  void read_client(Client& client);
  void handle_line(Client& client, std::string_view line);
  void queue_reply(Client& client, const std::string& line);
  bool queue_watch_update(Client& client, const std::string& line);
  void close_with_error(Client& client, std::string_view message);
  void evict(Client& client);
  void enforce_timeouts(Clock::time_point now);
  [[nodiscard]] Clock::time_point next_deadline(const Client& client) const;
  void flush_client(Client& client);
  std::string status_line();
  std::string error_line(std::string_view message);

  StatusServerConfig config_;
  StatusProvider status_provider_;
  SnapshotProvider snapshot_provider_;
  std::string config_text_;
  int listen_fd_ = -1;
  int wake_read_fd_ = -1;
  int wake_write_fd_ = -1;
  std::thread thread_;
  std::vector<std::unique_ptr<Client>> clients_;

  struct AtomicCounters {
    std::atomic<std::uint64_t> clients{0}, clients_accepted{0}, clients_evicted{0}, requests{0}, errors{0},
        dropped_updates{0}, disconnected_slow_clients{0}, disconnected_long_lines{0}, disconnected_idle{0},
        disconnected_stalled_requests{0};
  };
  AtomicCounters counters_;
};

// Standard base64 (RFC 4648, with padding). decode_base64 returns nullopt on
// any character outside the alphabet or a bad length.
std::string encode_base64(const std::uint8_t* data, std::size_t size);
std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text);

}  // namespace travd
