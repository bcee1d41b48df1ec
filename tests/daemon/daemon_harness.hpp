// The world around a running `travd run`: what systemd, the motion
// controller, the UDP motor controller and a field engineer would see of it.
//
// Purpose: the whole-daemon tests start the real travd binary as a child
// process and observe it only through its public interfaces (the sd_notify
// socket, the shared-memory map, UDP datagrams, the status socket, signals
// and the exit status), never through its libraries, so that they test the
// daemon as deployed.
//
// Contract:
//  - ScratchDir: a fresh directory under /tmp (short, because the status
//    socket path must fit sun_path), removed with everything in it.
//  - ChildProcess: posix_spawn (not fork: the test process has threads) with
//    an explicit environment and stdout/stderr sent to files. The destructor
//    SIGKILLs and reaps a child that is still running, so no failed REQUIRE
//    leaves a daemon behind.
//  - ShmNameGuard: shm_unlink()s the name on destruction (a daemon killed by
//    the guard above cannot unlink it itself).
//  - ShmView: a read-only mapping of the segment, read only through
//    travd_shm_read() of the public C header; it stays valid after the daemon
//    unlinks the name (what a controller holding the map sees at a stop).
//  - follow_until_input_ends(): watches capture_time_ns in the segment to see
//    the daemon's input stop, as a controller would.
//  - NotifySink: a bound abstract AF_UNIX datagram socket playing systemd's
//    part; a thread records every assignment line with its arrival time (the
//    test's steady clock and the kernel's SO_TIMESTAMPNS) and sender pid, closes fds passed along (BARRIER=1 carries one) and, the
//    moment READY=1 arrives, reads map_sequence from the shm segment so the
//    "ready only after the first map" ordering is checked as early as the
//    test can observe it.
//  - UdpMapSink: a UDP socket bound to 127.0.0.1 on a kernel-chosen port; a
//    thread feeds every datagram to udp::MapReassembler and keeps each
//    completed map by map_sequence, plus the kernel receive time of the first
//    (to order it against READY=1 whatever the test threads' scheduling).
//  - PrintFilesAtExit: dumps the child's log files at the end of a scope.
//  - status_request(): one request line on the status socket, one JSON reply.
//  - All waits are bounded; nothing here blocks forever.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "travd/travd_shm.h"
#include "udp/udp_map.hpp"

extern char** environ;

namespace travd::daemon_test {

using Clock = std::chrono::steady_clock;

inline double seconds_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

class ScratchDir {
 public:
  ScratchDir() {
    char pattern[] = "/tmp/travd_dtest_XXXXXX";
    if (mkdtemp(pattern) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

// The test's environment without the variables a test sets itself, so a
// developer's shell (or systemd running the test) cannot leak into the child.
inline std::vector<std::string> clean_environment() {
  static const char* const kDropped[] = {"NOTIFY_SOCKET=", "WATCHDOG_USEC=", "WATCHDOG_PID=", "LISTEN_FDS=",
                                         "LD_LIBRARY_PATH=", "FAKENECT_PATH="};
  std::vector<std::string> env;
  for (char** entry = environ; *entry != nullptr; ++entry) {
    bool dropped = false;
    for (const char* prefix : kDropped) dropped = dropped || std::strncmp(*entry, prefix, std::strlen(prefix)) == 0;
    if (!dropped) env.emplace_back(*entry);
  }
  return env;
}

class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::vector<std::string>& env,
               const std::string& stdout_path, const std::string& stderr_path) {
    if (argv.empty()) throw std::invalid_argument("ChildProcess: empty argv");
    std::vector<char*> argv_pointers, env_pointers;
    for (const auto& a : argv) argv_pointers.push_back(const_cast<char*>(a.c_str()));
    argv_pointers.push_back(nullptr);
    for (const auto& e : env) env_pointers.push_back(const_cast<char*>(e.c_str()));
    env_pointers.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // A default signal mask and dispositions, whatever the test runner set:
    // the SIGTERM checks must reach the daemon's own handler.
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t empty_mask, default_signals;
    sigemptyset(&empty_mask);
    sigemptyset(&default_signals);
    sigaddset(&default_signals, SIGTERM);
    sigaddset(&default_signals, SIGINT);
    sigaddset(&default_signals, SIGPIPE);
    sigaddset(&default_signals, SIGHUP);
    sigaddset(&default_signals, SIGUSR1);
    sigaddset(&default_signals, SIGUSR2);
    posix_spawnattr_setsigmask(&attributes, &empty_mask);
    posix_spawnattr_setsigdefault(&attributes, &default_signals);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    const int error = posix_spawn(&pid_, argv_pointers[0], &actions, &attributes, argv_pointers.data(),
                                  env_pointers.data());
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&actions);
    if (error != 0) throw std::runtime_error("posix_spawn " + argv[0] + ": " + std::strerror(error));
    started_ = Clock::now();
  }
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] Clock::time_point started() const { return started_; }

  // True while the child has not been reaped (reaps it when it has exited).
  bool running() {
    if (status_) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      status_ = status;
      exited_at_ = Clock::now();
    }
    return !status_;
  }
  void send_signal(int signal_number) {
    if (running()) ::kill(pid_, signal_number);
  }
  // The raw wait status once the child exited within timeout, else nullopt.
  // Polls every millisecond: the exit time is measured with it.
  std::optional<int> wait_for(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (running() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return status_;
  }
  [[nodiscard]] std::optional<Clock::time_point> exited_at() const { return exited_at_; }

 private:
  pid_t pid_ = -1;
  Clock::time_point started_;
  std::optional<int> status_;
  std::optional<Clock::time_point> exited_at_;
};

// Prints the tail of each file when the scope ends (also when a REQUIRE
// unwinds it), so `ctest --output-on-failure` shows what the daemon said.
class PrintFilesAtExit {
 public:
  explicit PrintFilesAtExit(std::vector<std::string> paths) : paths_(std::move(paths)) {}
  ~PrintFilesAtExit() {
    constexpr std::size_t kTailBytes = 6000;
    for (const auto& path : paths_) {
      std::ifstream in(path, std::ios::binary);
      std::ostringstream text;
      text << in.rdbuf();
      std::string content = text.str();
      if (content.size() > kTailBytes) content = "..." + content.substr(content.size() - kTailBytes);
      std::fprintf(stdout, "----- %s -----\n%s\n", path.c_str(), content.c_str());
    }
    std::fflush(stdout);
  }
  PrintFilesAtExit(const PrintFilesAtExit&) = delete;
  PrintFilesAtExit& operator=(const PrintFilesAtExit&) = delete;

 private:
  std::vector<std::string> paths_;
};

// -1 unless the wait status says "exited normally" (then the exit code).
inline int exit_code(int wait_status) { return WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1; }

class ShmNameGuard {
 public:
  explicit ShmNameGuard(std::string name) : name_(std::move(name)) { ::shm_unlink(name_.c_str()); }
  ~ShmNameGuard() { ::shm_unlink(name_.c_str()); }
  ShmNameGuard(const ShmNameGuard&) = delete;
  ShmNameGuard& operator=(const ShmNameGuard&) = delete;
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  std::string name_;
};

// A read-only mapping of the segment, and consistent copies through the
// public C header's travd_shm_read (the controller's way of reading it).
class ShmView {
 public:
  // Maps name when it exists and is at least a header; otherwise !valid().
  explicit ShmView(const std::string& name) {
    const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
    if (fd < 0) return;
    struct stat info {};
    if (::fstat(fd, &info) == 0 && static_cast<std::size_t>(info.st_size) >= TRAVD_SHM_HEADER_SIZE) {
      void* base = ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ, MAP_SHARED, fd, 0);
      if (base != MAP_FAILED) {
        base_ = base;
        size_ = static_cast<std::size_t>(info.st_size);
        // uint64_t storage: travd_shm_read wants an 8-byte aligned copy.
        copy_.resize((size_ + 7) / 8);
      }
    }
    ::close(fd);
  }
  ~ShmView() {
    if (base_ != nullptr) ::munmap(const_cast<void*>(base_), size_);
  }
  ShmView(const ShmView&) = delete;
  ShmView& operator=(const ShmView&) = delete;

  [[nodiscard]] bool valid() const { return base_ != nullptr; }
  // One consistent copy within max_attempts tries, or nullptr.
  const travd_shm_header* read(int max_attempts = 1000) {
    if (base_ == nullptr) return nullptr;
    for (int i = 0; i < max_attempts; ++i) {
      if (travd_shm_read(base_, copy_.data(), copy_.size() * 8) == 0) {
        return reinterpret_cast<const travd_shm_header*>(copy_.data());
      }
      std::this_thread::yield();
    }
    return nullptr;
  }
  // The live seqlock word and degraded bits (what a reader sees right now).
  [[nodiscard]] std::uint32_t live_sequence_word() const {
    return __atomic_load_n(&static_cast<const travd_shm_header*>(base_)->sequence, __ATOMIC_ACQUIRE);
  }
  [[nodiscard]] std::uint32_t live_degraded_bits() const {
    return __atomic_load_n(&static_cast<const travd_shm_header*>(base_)->degraded_bits, __ATOMIC_ACQUIRE);
  }

 private:
  const void* base_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::uint64_t> copy_;
};

// What a controller sees of the end of the daemon's input: the capture time
// of the published map stops advancing. (The daemon may keep publishing the
// last map flagged stale, so map_sequence alone does not show it.)
struct InputEndObservation {
  bool ended = false;  // capture_time_ns stood still for the quiet period
  std::size_t distinct_captures = 0;
  Clock::time_point last_new_capture_at{};
  std::uint64_t map_sequence_at_last_capture = 0;
  std::vector<std::uint64_t> last_capture_copy;  // shm copy when the last new capture appeared
  std::vector<std::uint64_t> latest_copy;        // shm copy at the end of the observation
};

inline const travd_shm_header* header_of(const std::vector<std::uint64_t>& copy) {
  return copy.empty() ? nullptr : reinterpret_cast<const travd_shm_header*>(copy.data());
}

// Same cells (state, probability, height) and the same window placement.
inline bool same_window_and_cells(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  const travd_shm_header* ha = header_of(a);
  const travd_shm_header* hb = header_of(b);
  if (ha == nullptr || hb == nullptr || ha->total_size != hb->total_size || ha->origin_ix != hb->origin_ix ||
      ha->origin_iy != hb->origin_iy) {
    return false;
  }
  return std::memcmp(travd_shm_cells(ha), travd_shm_cells(hb), ha->total_size - TRAVD_SHM_HEADER_SIZE) == 0;
}

// Polls the segment every 20 ms until no new capture time appeared for
// quiet_s (or timeout, or the daemon exited).
inline InputEndObservation follow_until_input_ends(const std::string& shm_name, ChildProcess& daemon, double quiet_s,
                                                   std::chrono::milliseconds timeout) {
  InputEndObservation seen;
  std::optional<ShmView> view;
  std::uint64_t last_capture_ns = 0;
  seen.last_new_capture_at = Clock::now();
  const auto give_up = Clock::now() + timeout;
  while (Clock::now() < give_up && daemon.running()) {
    if (!view || !view->valid()) view.emplace(shm_name);
    const travd_shm_header* header = view->valid() ? view->read() : nullptr;
    if (header != nullptr && header->map_sequence > 0) {
      const std::size_t words = (static_cast<std::size_t>(header->total_size) + 7) / 8;
      seen.latest_copy.assign(reinterpret_cast<const std::uint64_t*>(header),
                              reinterpret_cast<const std::uint64_t*>(header) + words);
      if (header->capture_time_ns != last_capture_ns) {
        last_capture_ns = header->capture_time_ns;
        ++seen.distinct_captures;
        seen.last_new_capture_at = Clock::now();
        seen.map_sequence_at_last_capture = header->map_sequence;
        seen.last_capture_copy = seen.latest_copy;
      }
    }
    if (seen.distinct_captures > 0 && seconds_between(seen.last_new_capture_at, Clock::now()) > quiet_s) {
      seen.ended = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return seen;
}

// CLOCK_REALTIME ns at which the kernel queued a datagram (SO_TIMESTAMPNS),
// 0 if it did not say. Comparable across sockets, unlike the time a test
// thread got round to reading it.
inline std::int64_t kernel_receive_ns(msghdr& message) {
  for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr; header = CMSG_NXTHDR(&message, header)) {
    if (header->cmsg_level == SOL_SOCKET && header->cmsg_type == SCM_TIMESTAMPNS) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(header), sizeof stamp);
      return static_cast<std::int64_t>(stamp.tv_sec) * 1'000'000'000 + stamp.tv_nsec;
    }
  }
  return 0;
}

struct NotifyLine {
  Clock::time_point at;
  std::int64_t kernel_ns = 0;  // see kernel_receive_ns
  std::string text;            // one "KEY=value" assignment
  std::optional<pid_t> sender_pid;
};

class NotifySink {
 public:
  explicit NotifySink(std::string shm_name) : shm_name_(std::move(shm_name)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("notify socket");
    const int on = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_PASSCRED, &on, sizeof on);
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    static std::atomic<int> instances{0};
    const std::string name = "travd-dtest-notify-" + std::to_string(::getpid()) + "-" + std::to_string(++instances);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    address.sun_path[0] = '\0';  // abstract: nothing to clean up in the file system
    std::memcpy(address.sun_path + 1, name.data(), name.size());
    const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
      ::close(fd_);
      throw std::runtime_error("notify bind");
    }
    address_ = "@" + name;
    thread_ = std::thread([this] { run(); });
  }
  ~NotifySink() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  NotifySink(const NotifySink&) = delete;
  NotifySink& operator=(const NotifySink&) = delete;

  [[nodiscard]] const std::string& address() const { return address_; }

  [[nodiscard]] std::vector<NotifyLine> lines() const {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  // Lines whose text starts with prefix.
  [[nodiscard]] std::vector<NotifyLine> lines_starting(const std::string& prefix) const {
    std::vector<NotifyLine> out;
    for (auto& line : lines()) {
      if (line.text.rfind(prefix, 0) == 0) out.push_back(line);
    }
    return out;
  }
  // Waits until a line equal to text has arrived; its arrival time.
  std::optional<Clock::time_point> wait_for_line(const std::string& text, std::chrono::milliseconds timeout) const {
    const auto deadline = Clock::now() + timeout;
    do {
      for (auto& line : lines()) {
        if (line.text == text) return line.at;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    } while (Clock::now() < deadline);
    return std::nullopt;
  }
  // map_sequence the segment held when READY=1 arrived (nullopt: no READY
  // yet, or no consistent map readable then).
  [[nodiscard]] std::optional<std::uint64_t> map_sequence_at_ready() const {
    std::lock_guard lock(mutex_);
    return map_sequence_at_ready_;
  }
  [[nodiscard]] bool segment_readable_at_ready() const {
    std::lock_guard lock(mutex_);
    return segment_readable_at_ready_;
  }

 private:
  void run() {
    std::vector<char> payload(8192);
    while (!stop_) {
      pollfd waiting{fd_, POLLIN, 0};
      if (::poll(&waiting, 1, 50) <= 0) continue;
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(ucred)) + CMSG_SPACE(sizeof(int) * 16) +
                                    CMSG_SPACE(sizeof(timespec))];
      iovec vector{payload.data(), payload.size()};
      msghdr message{};
      message.msg_iov = &vector;
      message.msg_iovlen = 1;
      message.msg_control = control;
      message.msg_controllen = sizeof control;
      const ssize_t received = ::recvmsg(fd_, &message, MSG_CMSG_CLOEXEC | MSG_DONTWAIT);
      if (received < 0) continue;
      const auto at = Clock::now();
      const std::int64_t kernel_ns = kernel_receive_ns(message);
      std::optional<pid_t> sender;
      for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr; header = CMSG_NXTHDR(&message, header)) {
        if (header->cmsg_level != SOL_SOCKET) continue;
        if (header->cmsg_type == SCM_CREDENTIALS) {
          ucred credentials{};
          std::memcpy(&credentials, CMSG_DATA(header), sizeof credentials);
          sender = credentials.pid;
        } else if (header->cmsg_type == SCM_RIGHTS) {
          const std::size_t fd_bytes = header->cmsg_len - CMSG_LEN(0);
          for (std::size_t i = 0; i < fd_bytes / sizeof(int); ++i) {
            int passed = -1;
            std::memcpy(&passed, CMSG_DATA(header) + i * sizeof(int), sizeof(int));
            ::close(passed);
          }
        }
      }
      // One datagram may carry several newline-separated assignments.
      std::string text(payload.data(), static_cast<std::size_t>(received));
      std::vector<NotifyLine> parsed;
      std::size_t start = 0;
      while (start <= text.size()) {
        const std::size_t end = text.find('\n', start);
        const std::string line = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
        if (!line.empty()) parsed.push_back(NotifyLine{at, kernel_ns, line, sender});
        if (end == std::string::npos) break;
        start = end + 1;
      }
      bool ready = false;
      for (auto& line : parsed) ready = ready || line.text == "READY=1";
      std::optional<std::uint64_t> sequence;
      bool readable = false;
      if (ready && !saw_ready_) {
        ShmView view(shm_name_);
        if (const travd_shm_header* header = view.read()) {
          readable = true;
          sequence = header->map_sequence;
        }
      }
      std::lock_guard lock(mutex_);
      if (ready && !saw_ready_) {
        saw_ready_ = true;
        map_sequence_at_ready_ = sequence;
        segment_readable_at_ready_ = readable;
      }
      for (auto& line : parsed) lines_.push_back(std::move(line));
    }
  }

  std::string shm_name_;
  int fd_ = -1;
  std::string address_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  std::vector<NotifyLine> lines_;
  bool saw_ready_ = false;
  bool segment_readable_at_ready_ = false;
  std::optional<std::uint64_t> map_sequence_at_ready_;
};

class UdpMapSink {
 public:
  static constexpr std::size_t kMaxKeptMaps = 4000;

  UdpMapSink() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("udp socket");
    // Room for a burst of several whole maps: a loaded 2-core machine may
    // leave this thread unscheduled for a while, and loss on loopback would
    // be the test's fault, not the daemon's.
    const int buffer_bytes = 8 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
    const int on = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = 0;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      ::close(fd_);
      throw std::runtime_error("udp bind");
    }
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~UdpMapSink() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  UdpMapSink(const UdpMapSink&) = delete;
  UdpMapSink& operator=(const UdpMapSink&) = delete;

  [[nodiscard]] std::uint16_t port() const { return port_; }
  [[nodiscard]] std::map<std::uint64_t, udp::ReceivedMap> maps() const {
    std::lock_guard lock(mutex_);
    return maps_;
  }
  [[nodiscard]] udp::ReassemblyCounters counters() const {
    std::lock_guard lock(mutex_);
    return reassembler_.counters();
  }
  // Kernel receive time (kernel_receive_ns) of the datagram that completed
  // the first map (nullopt: none yet).
  [[nodiscard]] std::optional<std::int64_t> first_map_kernel_ns() const {
    std::lock_guard lock(mutex_);
    return first_map_kernel_ns_;
  }

 private:
  void run() {
    std::vector<std::uint8_t> buffer(65536);
    while (!stop_) {
      pollfd waiting{fd_, POLLIN, 0};
      if (::poll(&waiting, 1, 50) <= 0) continue;
      for (;;) {
        alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) * 2];
        iovec vector{buffer.data(), buffer.size()};
        msghdr message{};
        message.msg_iov = &vector;
        message.msg_iovlen = 1;
        message.msg_control = control;
        message.msg_controllen = sizeof control;
        const ssize_t received = ::recvmsg(fd_, &message, MSG_DONTWAIT);
        if (received < 0) break;
        std::lock_guard lock(mutex_);
        const auto result =
            reassembler_.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(received)));
        if (result == udp::MapReassembler::Result::kCompleted) {
          if (!first_map_kernel_ns_) first_map_kernel_ns_ = kernel_receive_ns(message);
          if (maps_.size() < kMaxKeptMaps) maps_[reassembler_.last_map().map_sequence] = reassembler_.last_map();
        }
      }
    }
  }

  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  udp::MapReassembler reassembler_;
  std::map<std::uint64_t, udp::ReceivedMap> maps_;
  std::optional<std::int64_t> first_map_kernel_ns_;
};

// Sends request (one JSON line) to the status socket at path and returns the
// parsed one-line reply; nullopt when connecting, sending or reading fails
// within timeout or the reply is not JSON. error gets the reason.
inline std::optional<nlohmann::json> status_request(const std::string& path, const std::string& request,
                                                    std::string& error,
                                                    std::chrono::milliseconds timeout =
                                                        std::chrono::milliseconds(3000)) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = "socket failed";
    return std::nullopt;
  }
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.size() >= sizeof address.sun_path) {
    ::close(fd);
    error = "path too long";
    return std::nullopt;
  }
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    error = std::string("connect: ") + std::strerror(errno);
    ::close(fd);
    return std::nullopt;
  }
  const std::string line = request + "\n";
  if (::send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size())) {
    error = "send failed";
    ::close(fd);
    return std::nullopt;
  }
  std::string reply;
  const auto deadline = Clock::now() + timeout;
  char chunk[65536];
  while (reply.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) break;
    pollfd waiting{fd, POLLIN, 0};
    if (::poll(&waiting, 1, static_cast<int>(left)) <= 0) break;
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n <= 0) break;
    reply.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const std::size_t end = reply.find('\n');
  if (end == std::string::npos) {
    error = "no complete reply line (got " + std::to_string(reply.size()) + " bytes)";
    return std::nullopt;
  }
  try {
    return nlohmann::json::parse(reply.substr(0, end));
  } catch (const std::exception& e) {
    error = std::string("reply is not JSON: ") + e.what();
    return std::nullopt;
  }
}

// RFC 4648 base64 with padding, written here rather than taken from the
// daemon's libraries so the snapshot is checked by a second derivation.
inline std::optional<std::vector<std::uint8_t>> base64_decode(const std::string& text) {
  if (text.size() % 4 != 0) return std::nullopt;
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    int v[4];
    int padding = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + static_cast<std::size_t>(k)];
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        v[k] = 0;
        ++padding;
      } else {
        if (padding > 0) return std::nullopt;
        v[k] = value(c);
        if (v[k] < 0) return std::nullopt;
      }
    }
    const unsigned triple = (static_cast<unsigned>(v[0]) << 18) | (static_cast<unsigned>(v[1]) << 12) |
                            (static_cast<unsigned>(v[2]) << 6) | static_cast<unsigned>(v[3]);
    out.push_back(static_cast<std::uint8_t>(triple >> 16));
    if (padding < 2) out.push_back(static_cast<std::uint8_t>((triple >> 8) & 0xffu));
    if (padding < 1) out.push_back(static_cast<std::uint8_t>(triple & 0xffu));
  }
  return out;
}

// "key value" lines (the shm probe's report) into a map.
inline std::map<std::string, std::string> read_key_values(const std::string& path) {
  std::map<std::string, std::string> values;
  std::istringstream in(read_text_file(path));
  std::string key, value;
  while (in >> key >> value) values[key] = value;
  return values;
}

// Sleeps until predicate() holds or timeout passes; the predicate's last answer.
inline bool wait_until(const std::function<bool()>& predicate, std::chrono::milliseconds timeout,
                       std::chrono::milliseconds step = std::chrono::milliseconds(10)) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (predicate()) return true;
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(step);
  }
}

}  // namespace travd::daemon_test
