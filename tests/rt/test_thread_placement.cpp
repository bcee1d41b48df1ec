// Thread placement against what the kernel reports back (sched_getcpu,
// sched_getaffinity, pthread_getschedparam), both when privileges allow it
// and, in forked unprivileged children, when they do not.
#include <catch2/catch.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "rt/thread_placement.hpp"

using travd::rt::PlacementResult;
using travd::rt::ThreadPlacement;
using travd::rt::place_current_thread;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

// Placement changes the calling thread, so every probe runs on a fresh one
// and the test runner's own thread keeps its defaults.
template <class Probe>
auto on_new_thread(Probe probe) {
  decltype(probe()) out{};
  std::thread thread([&] { out = probe(); });
  thread.join();
  return out;
}

struct KernelView {
  PlacementResult result;
  int cpu_now = -1;
  int affinity_count = 0;
  bool affinity_has_cpu = false;
  int policy = -1;
  int priority = -1;
  std::string name;
};

KernelView place_and_look(const char* name, ThreadPlacement placement) {
  KernelView view;
  view.result = place_current_thread(name, placement);
  view.cpu_now = sched_getcpu();
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    view.affinity_count = CPU_COUNT(&set);
    view.affinity_has_cpu = placement.cpu >= 0 && placement.cpu < CPU_SETSIZE &&
                            CPU_ISSET(static_cast<std::size_t>(placement.cpu), &set);
  }
  sched_param param{};
  pthread_getschedparam(pthread_self(), &view.policy, &param);
  view.priority = param.sched_priority;
  char buffer[32] = {};
  pthread_getname_np(pthread_self(), buffer, sizeof(buffer));
  view.name = buffer;
  return view;
}

// What a forked child saw; fixed layout so it crosses a pipe as bytes.
struct ChildView {
  int setup_errno = 0;
  int fifo = 0;
  int pinned = 0;
  int sched_errno = 0;
  int policy = -1;
  int priority = -1;
  char message[400] = {};
};

ChildView child_view(const PlacementResult& result) {
  ChildView view;
  view.fifo = result.fifo ? 1 : 0;
  view.pinned = result.pinned ? 1 : 0;
  view.sched_errno = result.sched_errno;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &view.policy, &param);
  view.priority = param.sched_priority;
  std::strncpy(view.message, result.message.c_str(), sizeof(view.message) - 1);
  return view;
}

// Forks a child that gives up root (if it has it), keeps RLIMIT_RTPRIO at
// rtprio_limit, and runs `body` to fill `count` views.
template <class Body>
bool run_unprivileged_child(rlim_t rtprio_limit, ChildView* views, int count, Body body) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    ChildView setup;
    const rlimit limit{rtprio_limit, rtprio_limit};
    if (setrlimit(RLIMIT_RTPRIO, &limit) != 0) setup.setup_errno = errno;
    // Leaving uid 0 drops every capability, CAP_SYS_NICE included; the
    // RLIMIT_RTPRIO set above survives the switch.
    if (setup.setup_errno == 0 && geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) {
      setup.setup_errno = errno;
    }
    for (int i = 0; i < count; ++i) {
      ChildView view = setup.setup_errno == 0 ? body(i) : setup;
      if (write(fds[1], &view, sizeof(view)) != static_cast<ssize_t>(sizeof(view))) _exit(2);
    }
    _exit(0);
  }
  close(fds[1]);
  bool complete = true;
  for (int i = 0; i < count; ++i) {
    if (read(fds[0], &views[i], sizeof(ChildView)) != static_cast<ssize_t>(sizeof(ChildView))) complete = false;
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return complete && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

TEST_CASE("online_cpu_count matches the kernel") {
  CHECK(travd::rt::online_cpu_count() == static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
  CHECK(travd::rt::online_cpu_count() >= 1);
}

TEST_CASE("pinning to cpu 0 and to the last cpu moves the thread there and only there") {
  const KernelView on_first = on_new_thread([] { return place_and_look("rt-pin-first", {0, 0}); });
  CHECK(on_first.result.pinned);
  CHECK(on_first.result.granted());
  CHECK(on_first.result.affinity_errno == 0);
  CHECK(on_first.cpu_now == 0);
  CHECK(on_first.affinity_count == 1);
  CHECK(on_first.affinity_has_cpu);
  CHECK(on_first.name == "rt-pin-first");

  const int last = travd::rt::online_cpu_count() - 1;
  const KernelView on_last = on_new_thread([last] { return place_and_look("rt-pin-last", {last, 0}); });
  CHECK(on_last.result.pinned);
  CHECK(on_last.cpu_now == last);
  CHECK(on_last.affinity_count == 1);
  CHECK(on_last.affinity_has_cpu);
}

TEST_CASE("a cpu that does not exist is refused with a message and the thread stays unpinned") {
  const int online = travd::rt::online_cpu_count();
  const KernelView unpinned = on_new_thread([] { return place_and_look("rt-default", {}); });
  const KernelView refused = on_new_thread([online] { return place_and_look("rt-badcpu", {online, 0}); });
  CHECK_FALSE(refused.result.pinned);
  CHECK(refused.result.affinity_errno == EINVAL);
  CHECK_THAT(refused.result.message, StartsWith("cpu " + std::to_string(online) + " refused (only " +
                                                std::to_string(online) + " CPUs online"));
  CHECK_THAT(refused.result.message, Contains("running unpinned"));
  CHECK(refused.affinity_count == unpinned.affinity_count);

  const KernelView negative = on_new_thread([] { return place_and_look("rt-negcpu", {-7, 0}); });
  CHECK_FALSE(negative.result.pinned);
  CHECK_THAT(negative.result.message, StartsWith("cpu -7 refused"));

  CHECK(unpinned.result.granted());
  CHECK_FALSE(unpinned.result.pinned);
  CHECK_FALSE(unpinned.result.fifo);
}

TEST_CASE("thread names are truncated to the kernel's 15 characters") {
  const KernelView view = on_new_thread([] { return place_and_look("travd-normals-stage", {}); });
  CHECK(view.result.granted());
  CHECK(view.name == "travd-normals-s");
}

TEST_CASE("SCHED_FIFO in this process: granted and real, or refused with a message") {
  struct Outcome {
    KernelView fifo;
    KernelView back_to_other;
  };
  const Outcome outcome = on_new_thread([] {
    Outcome o;
    o.fifo = place_and_look("rt-fifo", {-1, 10});
    o.back_to_other = place_and_look("rt-fifo", {-1, 0});
    return o;
  });
  if (outcome.fifo.result.fifo) {
    WARN("SCHED_FIFO granted here");
    CHECK(outcome.fifo.result.granted());
    CHECK(outcome.fifo.policy == SCHED_FIFO);
    CHECK(outcome.fifo.priority == 10);
  } else {
    WARN("SCHED_FIFO refused here: " << outcome.fifo.result.message);
    CHECK(outcome.fifo.result.sched_errno != 0);
    CHECK_THAT(outcome.fifo.result.message, StartsWith("SCHED_FIFO 10 refused ("));
    CHECK_THAT(outcome.fifo.result.message, Contains("running SCHED_OTHER"));
    CHECK(outcome.fifo.policy == SCHED_OTHER);
  }
  // fifo_priority 0 always means SCHED_OTHER, even after a granted FIFO.
  CHECK(outcome.back_to_other.result.granted());
  CHECK(outcome.back_to_other.policy == SCHED_OTHER);
}

TEST_CASE("a priority outside 1..99 is refused without touching the policy") {
  const KernelView view = on_new_thread([] { return place_and_look("rt-badprio", {-1, 150}); });
  CHECK_FALSE(view.result.fifo);
  CHECK(view.result.sched_errno == EINVAL);
  CHECK_THAT(view.result.message, StartsWith("SCHED_FIFO 150 refused (priority must be 0 or 1..99)"));
  CHECK(view.policy == SCHED_OTHER);
}

TEST_CASE("without CAP_SYS_NICE and with RLIMIT_RTPRIO 0, SCHED_FIFO comes back as EPERM, pinning still works") {
  ChildView views[1];
  const bool ran = run_unprivileged_child(0, views, 1, [](int) {
    const PlacementResult result = place_current_thread(nullptr, {0, 50});
    ChildView view = child_view(result);
    view.setup_errno = sched_getcpu() == 0 ? 0 : -1;
    return view;
  });
  REQUIRE(ran);
  REQUIRE(views[0].setup_errno == 0);
  INFO("child message: " << views[0].message);
  CHECK(views[0].pinned == 1);
  CHECK(views[0].fifo == 0);
  CHECK(views[0].sched_errno == EPERM);
  CHECK(views[0].policy == SCHED_OTHER);
  CHECK_THAT(std::string(views[0].message),
             StartsWith("SCHED_FIFO 50 refused (EPERM: no CAP_SYS_NICE, RLIMIT_RTPRIO 0), running SCHED_OTHER"));
}

TEST_CASE("an unprivileged thread gets SCHED_FIFO up to its RLIMIT_RTPRIO and not above") {
  ChildView views[2];
  const bool ran = run_unprivileged_child(20, views, 2, [](int attempt) {
    return child_view(place_current_thread(nullptr, {-1, attempt == 0 ? 30 : 10}));
  });
  REQUIRE(ran);
  rlimit current{};
  REQUIRE(getrlimit(RLIMIT_RTPRIO, &current) == 0);
  if (views[0].setup_errno != 0 && current.rlim_max != RLIM_INFINITY && current.rlim_max < 20) {
    // Raising the hard limit needs CAP_SYS_RESOURCE, which some sandboxes
    // withhold even from root; then only the refusal path can be shown here.
    WARN("cannot raise RLIMIT_RTPRIO to 20 here (hard limit " << current.rlim_max << "): rlimit grant not tested");
    CHECK(views[0].setup_errno == EPERM);
    return;
  }
  REQUIRE(views[0].setup_errno == 0);
  INFO("above the limit: " << views[0].message);
  CHECK(views[0].fifo == 0);
  CHECK(views[0].sched_errno == EPERM);
  CHECK_THAT(std::string(views[0].message), StartsWith("SCHED_FIFO 30 refused (EPERM: no CAP_SYS_NICE, RLIMIT_RTPRIO 20)"));
  INFO("within the limit: " << views[1].message);
  if (views[1].fifo == 1) {
    CHECK(views[1].policy == SCHED_FIFO);
    CHECK(views[1].priority == 10);
    CHECK(std::string(views[1].message).empty());
  } else {
    // Permission was there, so only the RT bandwidth of the cgroup can refuse.
    CHECK(views[1].sched_errno == EPERM);
    CHECK_THAT(std::string(views[1].message), Contains("no real-time runtime"));
  }
}

TEST_CASE("ThreadPlacementReport: each thread fills its slot, the main thread prints one line") {
  const int online = travd::rt::online_cpu_count();
  travd::rt::ThreadPlacementReport report({{"acquire", {-1, 0}}, {"normals", {online, 0}}, {"label", {0, 150}}});
  REQUIRE(report.size() == 3);
  CHECK(report.recorded_count() == 0);
  CHECK(report.result(1) == nullptr);
  CHECK(report.summary_line() ==
        "travd: threads: acquire: placement not reported; normals: placement not reported; label: placement not reported");

  std::thread threads[3];
  for (std::size_t slot = 0; slot < 3; ++slot) threads[slot] = std::thread([&report, slot] { report.apply_to_current_thread(slot); });
  const bool all_in = report.wait_all_recorded(std::chrono::seconds(5));
  for (auto& thread : threads) thread.join();
  REQUIRE(all_in);
  REQUIRE(report.all_recorded());
  REQUIRE(report.result(0) != nullptr);
  CHECK(report.result(0)->granted());
  REQUIRE(report.result(2) != nullptr);
  CHECK(report.result(2)->pinned);
  const std::string line = report.summary_line();
  CHECK_THAT(line, StartsWith("travd: threads: normals: cpu " + std::to_string(online) + " refused (only "));
  CHECK_THAT(line, Contains("), running unpinned; label: SCHED_FIFO 150 refused (priority must be 0 or 1..99), running SCHED_OTHER"));
  CHECK_THAT(line, !Contains("acquire"));

  CHECK_FALSE(report.record(0, PlacementResult{}));  // a slot is written once
  CHECK_THROWS_AS(report.record(3, PlacementResult{}), std::out_of_range);
}

TEST_CASE("ThreadPlacementReport: an all-granted start prints nothing, a missing thread times out") {
  travd::rt::ThreadPlacementReport granted({{"fuse", {0, 0}}});
  std::thread fuse([&granted] { granted.apply_to_current_thread(0); });
  CHECK(granted.wait_all_recorded(std::chrono::seconds(5)));
  fuse.join();
  CHECK(granted.summary_line().empty());

  travd::rt::ThreadPlacementReport missing({{"acquire", {}}, {"label", {}}});
  std::thread acquire([&missing] { missing.apply_to_current_thread(0); });
  const auto start = std::chrono::steady_clock::now();
  const bool all_in = missing.wait_all_recorded(std::chrono::milliseconds(80));
  const auto waited = std::chrono::steady_clock::now() - start;
  acquire.join();
  CHECK_FALSE(all_in);
  CHECK(waited >= std::chrono::milliseconds(64));
  CHECK(missing.summary_line() == "travd: threads: label: placement not reported");
}

TEST_CASE("thread CPU time grows for a busy thread and not for a sleeping one") {
  std::atomic<int> phase{0};  // 1: busy thread has burnt 50 ms of CPU; 2: may exit
  std::thread busy([&phase] {
    const double start_s = travd::rt::current_thread_cpu_time_s();
    volatile std::uint64_t sink = 0;
    while (travd::rt::current_thread_cpu_time_s() - start_s < 0.05) sink = sink + 1;
    phase.store(1);
    while (phase.load() != 2) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  std::thread sleeper([&phase] {
    while (phase.load() != 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  });
  const auto start = std::chrono::steady_clock::now();
  while (phase.load() != 1) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double busy_s = travd::rt::thread_cpu_time_s(busy.native_handle());
  const double sleeper_s = travd::rt::thread_cpu_time_s(sleeper.native_handle());
  phase.store(2);
  busy.join();
  sleeper.join();
  CHECK(busy_s >= 0.05);
  CHECK(busy_s <= wall_s + 0.05);  // one thread cannot use more CPU than wall time
  CHECK(sleeper_s >= 0.0);
  CHECK(sleeper_s < 0.03);
  const double self_s = travd::rt::current_thread_cpu_time_s();
  CHECK(std::isfinite(self_s));
  CHECK(self_s > 0.0);
}
