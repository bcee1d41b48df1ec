// The seqlock under real concurrency: a separate reader PROCESS (fork) copies
// the segment with travd_shm_read as fast as it can while this process
// publishes maps in which every cell encodes the map's sequence number
// (height_mm = map_sequence mod 30000, robot x = map_sequence). An accepted
// copy whose cells disagree with each other or with its header is torn; the
// protocol promises none. The child also takes unprotected copies (plain
// memcpy) and counts how many of those are torn, which shows the check would
// notice a broken protocol (reported, not asserted: it depends on scheduling).
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "shm/shm_map.hpp"
#include "shm_test_support.hpp"

namespace {

constexpr int kSideCells = 256;  // 256 KiB of cells: a copy takes long enough to overlap publishes
constexpr double kReadSeconds = 1.5;

struct ReaderResult {
  std::uint64_t attempts = 0;
  std::uint64_t accepted = 0;
  std::uint64_t torn = 0;            // accepted but inconsistent: must be 0
  std::uint64_t distinct_maps = 0;   // changes of map_sequence between accepted copies
  std::uint64_t raw_copies = 0;
  std::uint64_t raw_torn = 0;        // unprotected copies that were inconsistent
  double seconds = 0.0;
};

double monotonic_s() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

// True when every cell and the pose agree with the header's map_sequence.
bool consistent(const void* copy) {
  const auto* h = static_cast<const travd_shm_header*>(copy);
  if (h->map_sequence == 0) return true;  // the empty initial window
  const auto expected_mm = static_cast<std::int16_t>(h->map_sequence % 30000);
  if (h->robot_x_m != static_cast<double>(h->map_sequence)) return false;
  const travd_shm_cell* cells = travd_shm_cells(copy);
  const std::size_t n = static_cast<std::size_t>(h->width_cells) * h->height_cells;
  for (std::size_t i = 0; i < n; ++i) {
    if (cells[i].height_mm != expected_mm || cells[i].state != cells[0].state ||
        cells[i].p_non_traversable != cells[0].p_non_traversable) {
      return false;
    }
  }
  return true;
}

ReaderResult hammer(const std::string& name) {
  ReaderResult result;
  travd::test::ShmReader reader(name);  // maps the segment; copies go to private buffers
  std::vector<std::uint64_t> copy((reader.size() + 7) / 8);
  std::vector<std::uint64_t> raw((reader.size() + 7) / 8);
  std::uint64_t last_sequence = 0;
  const double start = monotonic_s();
  double now = start;
  while (now - start < kReadSeconds) {
    ++result.attempts;
    if (travd_shm_read(reader.base(), copy.data(), reader.size()) == 0) {
      ++result.accepted;
      if (!consistent(copy.data())) ++result.torn;
      const std::uint64_t sequence = reinterpret_cast<const travd_shm_header*>(copy.data())->map_sequence;
      if (sequence != last_sequence) ++result.distinct_maps;
      last_sequence = sequence;
    }
    if ((result.attempts & 7) == 0) {  // an unprotected copy now and then
      std::memcpy(raw.data(), reader.base(), reader.size());
      ++result.raw_copies;
      if (!consistent(raw.data())) ++result.raw_torn;
    }
    now = monotonic_s();
  }
  result.seconds = now - start;
  return result;
}

}  // namespace

TEST_CASE("a reader process never accepts a torn map", "[shm]") {
  const std::string name = travd::test::unique_shm_name("torn");
  travd::ShmMapWriter writer(name, kSideCells, kSideCells);
  travd::TraversabilityMap map(travd::FuseConfig{}, 0.04);
  map.reserve_tiles(32);

  int pipe_fds[2];
  REQUIRE(pipe(pipe_fds) == 0);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    close(pipe_fds[0]);
    int status = 0;
    try {
      const ReaderResult result = hammer(name);
      if (write(pipe_fds[1], &result, sizeof result) != static_cast<ssize_t>(sizeof result)) status = 2;
    } catch (...) {
      status = 3;
    }
    _exit(status);  // never return into the test framework
  }
  close(pipe_fds[1]);

  // Window centred on (0, 0): cells -128..127 in both axes.
  std::uint64_t publishes = 0;
  int status = 0;
  const double deadline = monotonic_s() + kReadSeconds + 5.0;
  while (waitpid(child, &status, WNOHANG) == 0 && monotonic_s() < deadline) {
    const std::uint64_t next = writer.map_sequence() + 1;
    const float height_m = static_cast<float>(next % 30000) / 1000.0f;
    // Every cell's first height sample is its fused height exactly (fuse/map_cell.hpp).
    map.clear();
    for (std::int32_t iy = -kSideCells / 2; iy < kSideCells / 2; ++iy) {
      for (std::int32_t ix = -kSideCells / 2; ix < kSideCells / 2; ++ix) {
        map.update(ix, iy, travd::Traversability::kNonTraversable, 1.0, height_m);
      }
    }
    travd::RobotPose pose;
    pose.position_m.x() = static_cast<double>(next);
    writer.publish(map, 0.0, 0.0, pose, next, 0);
    ++publishes;
  }
  if (monotonic_s() >= deadline) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    FAIL("reader process did not finish");
  }
  ReaderResult result;
  const ssize_t got = read(pipe_fds[0], &result, sizeof result);
  close(pipe_fds[0]);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  REQUIRE(got == static_cast<ssize_t>(sizeof result));

  std::printf("shm torn test: %llu publishes; reader %llu attempts, %llu accepted (%.0f reads/s), "
              "%llu distinct maps, %llu torn; unprotected memcpy: %llu of %llu torn\n",
              static_cast<unsigned long long>(publishes), static_cast<unsigned long long>(result.attempts),
              static_cast<unsigned long long>(result.accepted), static_cast<double>(result.accepted) / result.seconds,
              static_cast<unsigned long long>(result.distinct_maps), static_cast<unsigned long long>(result.torn),
              static_cast<unsigned long long>(result.raw_torn), static_cast<unsigned long long>(result.raw_copies));
  CHECK(result.torn == 0);
  CHECK(result.accepted > 100);
  // The reader saw the maps change underneath it, so the test exercised
  // concurrent publishes rather than a quiet segment.
  CHECK(result.distinct_maps > 10);
  CHECK(publishes > 10);
}
