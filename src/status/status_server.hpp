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
//                                       usable.
//   Too many clients                 -> {"error":"too many clients"} then close.
//   Request line > max_request_bytes -> {"error":"request line too long"} then
//                                       close.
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
};

struct StatusSocketCounters {
  std::uint64_t clients = 0;           // connected now
  std::uint64_t clients_accepted = 0;  // since start
  std::uint64_t clients_refused = 0;   // over max_clients
  std::uint64_t requests = 0;
  std::uint64_t errors = 0;            // error replies sent
  std::uint64_t dropped_updates = 0;   // watch updates that did not fit a client buffer
  std::uint64_t disconnected_slow_clients = 0;
  std::uint64_t disconnected_long_lines = 0;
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
  // of file) and starts the server thread. Throws InputError naming the path
  // and the errno text on failure; no thread is left running then.
  void start();
  // Wakes the thread, closes every client, removes the socket file, joins.
  // Idempotent; returns within a poll wake-up (well under 100 ms).
  void stop();

  [[nodiscard]] bool running() const { return thread_.joinable(); }
  [[nodiscard]] StatusSocketCounters counters() const;
  [[nodiscard]] const StatusServerConfig& config() const { return config_; }

 private:
  struct Client;
  void run();
  void accept_clients();
  void read_client(Client& client);
  void handle_line(Client& client, std::string_view line);
  void queue_reply(Client& client, const std::string& line);
  bool queue_watch_update(Client& client, const std::string& line);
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
    std::atomic<std::uint64_t> clients{0}, clients_accepted{0}, clients_refused{0}, requests{0},
        errors{0}, dropped_updates{0}, disconnected_slow_clients{0}, disconnected_long_lines{0};
  };
  AtomicCounters counters_;
};

// Standard base64 (RFC 4648, with padding). decode_base64 returns nullopt on
// any character outside the alphabet or a bad length.
std::string encode_base64(const std::uint8_t* data, std::size_t size);
std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text);

}  // namespace travd
