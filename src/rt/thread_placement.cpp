#include "rt/thread_placement.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

namespace travd::rt {
namespace {

constexpr std::size_t kMaxThreadName = 15;  // TASK_COMM_LEN - 1

std::string errno_text(int error) {
  // strerrorname_np/strerrordesc_np (glibc 2.32) are thread-safe, unlike strerror.
  const char* name = strerrorname_np(error);
  const char* desc = strerrordesc_np(error);
  std::string text = name != nullptr ? name : "errno " + std::to_string(error);
  if (desc != nullptr) text += std::string(": ") + desc;
  return text;
}

void append_part(std::string& message, const std::string& part) {
  if (!message.empty()) message += ", ";
  message += part;
}

std::string name_refusal(const char* thread_name) {
  char truncated[kMaxThreadName + 1] = {};
  std::strncpy(truncated, thread_name, kMaxThreadName);
  const int rc = pthread_setname_np(pthread_self(), truncated);
  if (rc == 0) return {};
  return std::string("name \"") + truncated + "\" refused (" + errno_text(rc) + ")";
}

std::string pin(int cpu, PlacementResult& result) {
  const std::string what = "cpu " + std::to_string(cpu) + " refused (";
  const std::string instead = "), running unpinned";
  if (cpu < 0) {
    result.affinity_errno = EINVAL;
    return what + "not a CPU index; -1 means unpinned" + instead;
  }
  const int online = online_cpu_count();
  if (cpu >= online || cpu >= CPU_SETSIZE) {
    result.affinity_errno = EINVAL;
    return what + "only " + std::to_string(online) + " CPUs online: 0.." + std::to_string(online - 1) + instead;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (rc == 0) {
    result.pinned = true;
    return {};
  }
  result.affinity_errno = rc;
  const std::string why = rc == EINVAL ? "EINVAL: not in this process's allowed CPU set" : errno_text(rc);
  return what + why + instead;
}

std::string fifo_eperm_reason(int priority) {
  rlimit limit{};
  if (getrlimit(RLIMIT_RTPRIO, &limit) != 0) return "EPERM: no CAP_SYS_NICE";
  const bool rlimit_allows = limit.rlim_cur == RLIM_INFINITY || limit.rlim_cur >= static_cast<rlim_t>(priority);
  if (rlimit_allows) {
    // Permission was there, so the kernel's RT bandwidth (cgroup cpu.rt_runtime_us) said no.
    return "EPERM: no real-time runtime granted to this cgroup";
  }
  return "EPERM: no CAP_SYS_NICE, RLIMIT_RTPRIO " + std::to_string(limit.rlim_cur);
}

std::string schedule(int fifo_priority, PlacementResult& result) {
  if (fifo_priority == 0) {
    int policy = SCHED_OTHER;
    sched_param current{};
    if (pthread_getschedparam(pthread_self(), &policy, &current) == 0 && policy == SCHED_OTHER) return {};
    sched_param other{};
    other.sched_priority = 0;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_OTHER, &other);
    if (rc == 0) return {};
    result.sched_errno = rc;
    return "SCHED_OTHER refused (" + errno_text(rc) + "), keeping the inherited policy";
  }
  const std::string what = "SCHED_FIFO " + std::to_string(fifo_priority) + " refused (";
  const std::string instead = "), running SCHED_OTHER";
  const int min_priority = sched_get_priority_min(SCHED_FIFO);
  const int max_priority = sched_get_priority_max(SCHED_FIFO);
  if (fifo_priority < min_priority || fifo_priority > max_priority) {
    result.sched_errno = EINVAL;
    return what + "priority must be 0 or " + std::to_string(min_priority) + ".." + std::to_string(max_priority) +
           instead;
  }
  sched_param param{};
  param.sched_priority = fifo_priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    result.fifo = true;
    return {};
  }
  result.sched_errno = rc;
  return what + (rc == EPERM ? fifo_eperm_reason(fifo_priority) : errno_text(rc)) + instead;
}

}  // namespace

int online_cpu_count() noexcept {
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  if (online < 1) return 1;
  if (online > std::numeric_limits<int>::max()) return std::numeric_limits<int>::max();
  return static_cast<int>(online);
}

PlacementResult place_current_thread(const char* thread_name, const ThreadPlacement& placement) {
  PlacementResult result;
  // Name first, so a refusal below already shows under the right name in top/ps.
  if (thread_name != nullptr) append_part(result.message, name_refusal(thread_name));
  // Pin before raising the priority: a FIFO thread should not start on the wrong core.
  if (placement.cpu != -1) {
    const std::string refusal = pin(placement.cpu, result);
    if (!refusal.empty()) append_part(result.message, refusal);
  }
  const std::string refusal = schedule(placement.fifo_priority, result);
  if (!refusal.empty()) append_part(result.message, refusal);
  return result;
}

double thread_cpu_time_s(pthread_t thread) noexcept {
  clockid_t clock{};
  if (pthread_getcpuclockid(thread, &clock) != 0) return std::numeric_limits<double>::quiet_NaN();
  timespec ts{};
  if (clock_gettime(clock, &ts) != 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double current_thread_cpu_time_s() noexcept {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

ThreadPlacementReport::ThreadPlacementReport(std::vector<ThreadRequest> requests)
    : requests_(std::move(requests)), slots_(std::make_unique<Slot[]>(requests_.size())) {}

PlacementResult ThreadPlacementReport::apply_to_current_thread(std::size_t slot) {
  const ThreadRequest& wanted = requests_.at(slot);
  PlacementResult result = place_current_thread(wanted.name.c_str(), wanted.placement);
  record(slot, result);
  return result;
}

bool ThreadPlacementReport::record(std::size_t slot, PlacementResult result) {
  if (slot >= requests_.size()) throw std::out_of_range("ThreadPlacementReport: no slot " + std::to_string(slot));
  Slot& target = slots_[slot];
  if (target.claimed.exchange(true, std::memory_order_relaxed)) return false;
  target.result = std::move(result);
  target.ready.store(true, std::memory_order_release);
  recorded_.fetch_add(1, std::memory_order_acq_rel);
  slot_recorded_.ring();
  return true;
}

bool ThreadPlacementReport::wait_all_recorded(std::chrono::nanoseconds timeout) noexcept {
  constexpr std::chrono::nanoseconds kMaxTimeout = std::chrono::hours(24 * 365);  // keeps now + timeout finite
  const auto deadline = std::chrono::steady_clock::now() + std::min(timeout, kMaxTimeout);
  while (!all_recorded()) {
    // A ring may belong to a slot we already counted; re-checking is cheap.
    if (!slot_recorded_.wait_until(deadline)) return all_recorded();
  }
  return true;
}

const PlacementResult* ThreadPlacementReport::result(std::size_t slot) const noexcept {
  if (slot >= requests_.size()) return nullptr;
  const Slot& source = slots_[slot];
  return source.ready.load(std::memory_order_acquire) ? &source.result : nullptr;
}

std::string ThreadPlacementReport::summary_line() const {
  std::string problems;
  for (std::size_t slot = 0; slot < requests_.size(); ++slot) {
    const PlacementResult* got = result(slot);
    if (got != nullptr && got->granted()) continue;
    if (!problems.empty()) problems += "; ";
    problems += requests_[slot].name + ": " + (got == nullptr ? std::string("placement not reported") : got->message);
  }
  return problems.empty() ? std::string() : "travd: threads: " + problems;
}

}  // namespace travd::rt
