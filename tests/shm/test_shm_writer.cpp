// ShmMapWriter against a hand-built TraversabilityMap, read back through the
// public C reader. Expected probabilities follow from Eq. 13 by hand:
//   non-traversable at l = 1: P = 0.5 + 1/3 = 5/6; twice: odds 25 -> 25/26
//   traversable at l = 2: P = 1/3;  non-traversable at l = 2: P = 2/3
//   non-traversable at l = 3: P = 0.5 + 1/11 = 13/22 (inside the 0.1 band)
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <time.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "core/error.hpp"
#include "shm/shm_map.hpp"
#include "shm_test_support.hpp"
#include "travd_version.h"

using travd::CellState;
using travd::InputError;
using travd::RobotPose;
using travd::ShmMapWriter;
using travd::Traversability;
using travd::TraversabilityMap;
using travd::test::ShmReader;
using travd::test::unique_shm_name;

namespace {

constexpr auto kBlocked = Traversability::kNonTraversable;
constexpr auto kFree = Traversability::kTraversable;

bool segment_exists(const std::string& name) {
  const int fd = shm_open(name.c_str(), O_RDONLY, 0);
  if (fd >= 0) close(fd);
  return fd >= 0;
}

}  // namespace

TEST_CASE("a new segment holds an empty, valid window before the first map", "[shm]") {
  const std::string name = unique_shm_name("empty");
  ShmMapWriter writer(name, 5, 3);
  ShmReader reader(name);
  CHECK(reader.size() == 192u + 4u * 15u);
  REQUIRE(reader.read());
  const travd_shm_header& h = reader.header();
  CHECK(h.map_sequence == 0);
  CHECK(h.width_cells == 5);
  CHECK(h.height_cells == 3);
  CHECK(h.count_unobserved == 15);
  CHECK(h.writer_pid == static_cast<std::uint32_t>(getpid()));
  // The writer states its version in the word that was reserved_188:
  // major << 16 | minor << 8 | patch of the project version.
  CHECK(h.writer_version == TRAVD_VERSION_WORD);
  CHECK(std::to_string(h.writer_version >> 16) + "." + std::to_string((h.writer_version >> 8) & 0xffu) + "." +
            std::to_string(h.writer_version & 0xffu) ==
        TRAVD_VERSION_STRING);
  CHECK(h.sequence % 2 == 0);
  CHECK(reader.cell(4, 2).state == TRAVD_SHM_STATE_UNOBSERVED);
  CHECK(reader.cell(4, 2).height_mm == TRAVD_SHM_HEIGHT_NONE);
}

TEST_CASE("publish writes the snapped robot-centred window with exact cell values", "[shm]") {
  TraversabilityMap map(travd::FuseConfig{}, 0.25);
  // Centre (1.30, -0.60) m lies in cell (5, -3); an 8 x 6 window starts
  // 4 and 3 cells before it: columns ix 1..8, rows iy -6..-1.
  map.update(2, -5, kBlocked, 1.0, 0.123f);  // column 1, row 1
  map.update(2, -5, kBlocked, 1.0, 0.123f);
  map.update(3, -5, kFree, 2.0, -0.5f);     // column 2, row 1
  map.update(1, -6, kBlocked, 3.0, 0.0f);   // column 0, row 0: unknown
  map.update(8, -1, kBlocked, 2.0, 40.0f);  // column 7, row 5: height saturates
  map.update(5, -3, kFree, 2.0, -40.0f);    // column 4, row 3
  // Just outside each edge of the window: must not appear.
  map.update(9, -1, kBlocked, 1.0, 1.0f);
  map.update(1, 0, kBlocked, 1.0, 1.0f);
  map.update(0, -6, kBlocked, 1.0, 1.0f);
  map.update(1, -7, kBlocked, 1.0, 1.0f);
  REQUIRE(map.state(1, -6) == CellState::kUnknown);

  const std::string name = unique_shm_name("publish");
  ShmMapWriter writer(name, 8, 6);
  RobotPose pose;
  pose.position_m = {1.30, -0.60, 0.25};
  pose.orientation = Eigen::Quaterniond(std::cos(0.25), 0.0, 0.0, std::sin(0.25));  // yaw 0.5 rad
  writer.publish(map, 1.30, -0.60, pose, 123456789012ULL, TRAVD_SHM_DEGRADED_TRUNCATED_VIEW);
  CHECK(writer.map_sequence() == 1);

  ShmReader reader(name);
  REQUIRE(reader.read());
  const travd_shm_header& h = reader.header();
  CHECK(h.map_sequence == 1);
  CHECK(h.origin_ix == 1);
  CHECK(h.origin_iy == -6);
  CHECK(h.origin_x_m == 0.25);
  CHECK(h.origin_y_m == -1.5);
  CHECK(h.cell_m == 0.25);
  CHECK(h.robot_x_m == 1.30);
  CHECK(h.robot_y_m == -0.60);
  CHECK(h.robot_z_m == 0.25);
  CHECK(h.robot_qz == Approx(std::sin(0.25)));
  CHECK(h.robot_qw == Approx(std::cos(0.25)));
  CHECK(h.robot_qx == 0.0);
  CHECK(h.capture_time_ns == 123456789012ULL);
  CHECK(h.publish_time_ns > 0);
  CHECK(h.degraded_bits == TRAVD_SHM_DEGRADED_TRUNCATED_VIEW);
  CHECK(h.count_unobserved == 43);
  CHECK(h.count_unknown == 1);
  CHECK(h.count_traversable == 2);
  CHECK(h.count_non_traversable == 2);

  const travd_shm_cell blocked = reader.cell(1, 1);
  CHECK(blocked.state == TRAVD_SHM_STATE_NON_TRAVERSABLE);
  CHECK(blocked.p_non_traversable == std::lround(255.0 * 25.0 / 26.0));
  CHECK(blocked.height_mm == 123);
  const travd_shm_cell free_cell = reader.cell(2, 1);
  CHECK(free_cell.state == TRAVD_SHM_STATE_TRAVERSABLE);
  CHECK(free_cell.p_non_traversable == 85);  // 255 / 3
  CHECK(free_cell.height_mm == -500);
  const travd_shm_cell unknown = reader.cell(0, 0);
  CHECK(unknown.state == TRAVD_SHM_STATE_UNKNOWN);
  CHECK(unknown.p_non_traversable == std::lround(255.0 * 13.0 / 22.0));
  CHECK(unknown.height_mm == 0);
  const travd_shm_cell corner = reader.cell(7, 5);
  CHECK(corner.state == TRAVD_SHM_STATE_NON_TRAVERSABLE);
  CHECK(corner.p_non_traversable == 170);  // 255 * 2 / 3
  CHECK(corner.height_mm == 32767);
  CHECK(reader.cell(4, 3).height_mm == -32767);  // INT16_MIN stays "none"
  const travd_shm_cell never = reader.cell(3, 2);
  CHECK(never.state == TRAVD_SHM_STATE_UNOBSERVED);
  CHECK(never.p_non_traversable == TRAVD_SHM_PROBABILITY_PRIOR);
  CHECK(never.height_mm == TRAVD_SHM_HEIGHT_NONE);
  // The window's edges are unobserved although the map has cells just beyond.
  for (std::uint32_t row = 1; row < 6; ++row) CHECK(reader.cell(0, row).state == TRAVD_SHM_STATE_UNOBSERVED);
  for (std::uint32_t column = 0; column < 7; ++column) {
    CHECK(reader.cell(column, 5).state == TRAVD_SHM_STATE_UNOBSERVED);
  }
}

TEST_CASE("the window follows the robot and snaps to the map's cell grid", "[shm]") {
  TraversabilityMap map(travd::FuseConfig{}, 0.05);
  map.update(-1, -1, kBlocked, 1.0, 0.0f);
  const std::string name = unique_shm_name("snap");
  ShmMapWriter writer(name, 7, 4);  // odd width: 3 cells left of the centre cell
  ShmReader reader(name);

  // (-0.01, -0.01) m is in cell (-1, -1): floor, not truncation towards 0.
  writer.publish(map, -0.01, -0.01, RobotPose{}, 1, 0);
  REQUIRE(reader.read());
  CHECK(reader.header().origin_ix == -4);
  CHECK(reader.header().origin_iy == -3);
  CHECK(reader.header().origin_x_m == Approx(-0.20));
  CHECK(reader.cell(3, 2).state == TRAVD_SHM_STATE_NON_TRAVERSABLE);

  // 0.512 m / 0.05 = 10.24 -> cell 10; the blocked cell (-1, -1) is now
  // outside the window (columns 7..13).
  writer.publish(map, 0.512, 0.0, RobotPose{}, 2, 0);
  REQUIRE(reader.read());
  CHECK(reader.header().map_sequence == 2);
  CHECK(reader.header().origin_ix == 7);
  CHECK(reader.header().origin_iy == -2);
  CHECK(reader.header().count_non_traversable == 0);
  CHECK(reader.header().count_unobserved == 28);
}

TEST_CASE("a bad window centre is refused and the previous map stays", "[shm]") {
  TraversabilityMap map(travd::FuseConfig{}, 0.05);
  const std::string name = unique_shm_name("badcentre");
  ShmMapWriter writer(name, 4, 4);
  writer.publish(map, 0.0, 0.0, RobotPose{}, 1, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(writer.publish(map, nan, 0.0, RobotPose{}, 2, 0), Catch::Contains(name));
  CHECK_THROWS_AS(writer.publish(map, 0.0, 1e300, RobotPose{}, 2, 0), InputError);
  CHECK_THROWS_AS(writer.publish(map, 0.05 * 2147483647.0, 0.0, RobotPose{}, 2, 0), InputError);
  ShmReader reader(name);
  REQUIRE(reader.read());
  CHECK(reader.header().map_sequence == 1);
  CHECK(writer.map_sequence() == 1);
}

TEST_CASE("the destructor marks the map stopped and unlinks on request", "[shm]") {
  const std::string kept = unique_shm_name("kept");
  const std::string removed = unique_shm_name("removed");
  {
    ShmMapWriter keep({kept, 2, 2, 0640, false});
    ShmMapWriter remove(removed, 2, 2);
  }
  CHECK_FALSE(segment_exists(removed));
  REQUIRE(segment_exists(kept));
  {
    ShmReader reader(kept);
    REQUIRE(reader.read());
    CHECK((reader.header().degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0);
  }
  shm_unlink(kept.c_str());
}

TEST_CASE("a restarted writer replaces a segment left under its name", "[shm]") {
  const std::string name = unique_shm_name("restart");
  {
    ShmMapWriter old_writer({name, 2, 2, 0640, false});
  }
  ShmReader stale(name);
  ShmMapWriter writer(name, 6, 6);
  ShmReader fresh(name);
  CHECK(fresh.size() == 192u + 4u * 36u);
  REQUIRE(fresh.read());
  CHECK((fresh.header().degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) == 0);
  // The old mapping stays readable (no SIGBUS) and still says "stopped".
  REQUIRE(stale.read());
  CHECK(stale.header().width_cells == 2);
  CHECK((stale.header().degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0);
}

TEST_CASE("a replaced writer's destructor leaves the new segment alone", "[shm]") {
  const std::string name = unique_shm_name("replaced");
  auto old_writer = std::make_unique<ShmMapWriter>(name, 2, 2);  // unlinks on destruction
  ShmMapWriter new_writer(name, 3, 3);
  old_writer.reset();
  REQUIRE(segment_exists(name));
  ShmReader reader(name);
  REQUIRE(reader.read());
  CHECK(reader.header().width_cells == 3);
  CHECK((reader.header().degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) == 0);
}

TEST_CASE("the segment gets exactly the configured mode whatever the umask", "[shm]") {
  const mode_t old_umask = umask(077);
  const std::string name = unique_shm_name("mode");
  ShmMapWriter writer({name, 2, 2, 0640, true});
  ShmMapWriter other({name + "b", 2, 2, 0604, true});
  umask(old_umask);
  struct stat info {};
  REQUIRE(stat(("/dev/shm" + name).c_str(), &info) == 0);
  CHECK((info.st_mode & 0777) == 0640);
  REQUIRE(stat(("/dev/shm" + name + "b").c_str(), &info) == 0);
  CHECK((info.st_mode & 0777) == 0604);
}

TEST_CASE("bad names and sizes throw InputError naming the segment", "[shm]") {
  CHECK_THROWS_WITH(ShmMapWriter("travd_no_slash", 4, 4), Catch::Contains("travd_no_slash"));
  CHECK_THROWS_WITH(ShmMapWriter("/travd/nested", 4, 4), Catch::Contains("/travd/nested"));
  CHECK_THROWS_AS(ShmMapWriter("/", 4, 4), InputError);
  CHECK_THROWS_WITH(ShmMapWriter(unique_shm_name("zero"), 0, 4), Catch::Contains("cells per side"));
  CHECK_THROWS_AS(ShmMapWriter(unique_shm_name("huge"), 4, 100000), InputError);
  // Longer than NAME_MAX: refused before shm_open, by the rule the config
  // loader applies to [shm] name (shm_name_problem).
  const std::string long_name = "/" + std::string(300, 'x');
  CHECK_THROWS_WITH(ShmMapWriter(long_name, 4, 4), Catch::Contains(long_name) && Catch::Contains("1..249 characters"));
  // A NUL would make shm_open open the name cut short: refused, not truncated.
  const std::string cut = unique_shm_name("cut");
  CHECK_THROWS_WITH(ShmMapWriter(cut + std::string(1, '\0') + "tail", 4, 4),
                    Catch::StartsWith(cut + "\\0tail: ") && Catch::Contains("NUL"));
  CHECK(travd::shm_name_problem(cut).empty());
  CHECK_FALSE(travd::shm_name_problem(cut + std::string(1, '\0')).empty());
}

TEST_CASE("a segment another user owns cannot be taken over", "[shm]") {
  // Needs two users: as root, a child drops to nobody and tries to replace a
  // root-owned segment (the sticky /dev/shm forbids the unlink).
  if (geteuid() != 0) {
    WARN("not root: the cross-user permission case cannot be set up; checking only a read-denied open");
    const std::string name = unique_shm_name("denied");
    ShmMapWriter writer({name, 2, 2, 0200, true});
    CHECK(shm_open(name.c_str(), O_RDONLY, 0) == -1);
    CHECK(errno == EACCES);
    return;
  }
  const std::string name = unique_shm_name("owned");
  ShmMapWriter owner(name, 2, 2);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    int status = 3;
    if (setgid(65534) == 0 && setuid(65534) == 0) {
      try {
        ShmMapWriter intruder({name, 2, 2, 0640, false});
        status = 1;
      } catch (const InputError& error) {
        const std::string what = error.what();
        const bool named = what.find(name) != std::string::npos && what.find("errno") != std::string::npos;
        status = named && error.file() == name ? 0 : 2;
      } catch (...) {
        status = 4;
      }
    }
    _exit(status);
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);  // 1: no error; 2: error without name/errno; 3: setuid failed
  CHECK(segment_exists(name));      // the owner's segment survived
}

namespace {

std::uint64_t now_monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(now.tv_nsec);
}

}  // namespace

TEST_CASE("the heartbeat advances without a map, and the liveness rule follows it", "[shm]") {
  TraversabilityMap map(travd::FuseConfig{}, 0.05);
  const std::string name = unique_shm_name("heartbeat");
  auto writer = std::make_unique<ShmMapWriter>(name, 4, 4);
  ShmReader reader(name);
  REQUIRE(reader.read());
  // Alive before the first map, with the stated maximum age.
  CHECK(reader.header().heartbeat_ns > 0);
  CHECK(reader.header().liveness_max_age_ms == TRAVD_SHM_LIVENESS_MAX_AGE_MS);
  const void* copy = &reader.header();
  CHECK(travd_shm_max_age_ns(copy) == TRAVD_SHM_LIVENESS_MAX_AGE_MS * 1000000ULL);

  writer->publish(map, 0.0, 0.0, RobotPose{}, 1, 0);
  REQUIRE(reader.read());
  const travd_shm_header published = reader.header();
  CHECK(published.heartbeat_ns == published.publish_time_ns);
  CHECK(travd_shm_liveness(copy, published.heartbeat_ns) == TRAVD_SHM_LIVE);

  // heartbeat() moves heartbeat_ns alone: the map, its sequence and bits stay.
  while (now_monotonic_ns() <= published.heartbeat_ns) {
  }
  writer->heartbeat();
  REQUIRE(reader.read());
  const travd_shm_header beat = reader.header();
  CHECK(beat.heartbeat_ns > published.heartbeat_ns);
  CHECK(beat.map_sequence == published.map_sequence);
  CHECK(beat.publish_time_ns == published.publish_time_ns);
  CHECK(beat.degraded_bits == published.degraded_bits);
  CHECK(beat.sequence % 2 == 0);

  // The rule at the edge of the stated age, on the copy's own numbers.
  const std::uint64_t max_age_ns = travd_shm_max_age_ns(copy);
  CHECK(travd_shm_liveness(copy, beat.heartbeat_ns + max_age_ns) == TRAVD_SHM_LIVE);
  CHECK(travd_shm_liveness(copy, beat.heartbeat_ns + max_age_ns + 1) == TRAVD_SHM_NOT_LIVE_STALE);
  CHECK(travd_shm_heartbeat_age_ns(copy, beat.heartbeat_ns - 5) == 0);  // a clock read just before

  // A clean stop says so at once, whatever the age.
  writer.reset();
  REQUIRE(reader.read());
  CHECK(travd_shm_liveness(copy, reader.header().heartbeat_ns) == TRAVD_SHM_NOT_LIVE_STOPPED);
}

TEST_CASE("a writer that reports no heartbeat is judged by its publish time and the default age", "[shm]") {
  // An older writer of the same layout left heartbeat_ns and liveness_max_age_ms zero.
  travd_shm_header h{};
  h.publish_time_ns = 5'000'000'000ULL;
  CHECK(travd_shm_max_age_ns(&h) == TRAVD_SHM_LIVENESS_MAX_AGE_MS * 1000000ULL);
  CHECK(travd_shm_liveness(&h, h.publish_time_ns + TRAVD_SHM_LIVENESS_MAX_AGE_MS * 1000000ULL) == TRAVD_SHM_LIVE);
  CHECK(travd_shm_liveness(&h, h.publish_time_ns + TRAVD_SHM_LIVENESS_MAX_AGE_MS * 1000000ULL + 1) ==
        TRAVD_SHM_NOT_LIVE_STALE);
  h.liveness_max_age_ms = 50;
  CHECK(travd_shm_liveness(&h, h.publish_time_ns + 50'000'001ULL) == TRAVD_SHM_NOT_LIVE_STALE);
}

TEST_CASE("can_place says beforehand which centres publish() would refuse", "[shm]") {
  const std::string name = unique_shm_name("canplace");
  ShmMapWriter writer(name, 4, 4);
  CHECK(writer.can_place(1.0, -2.0, 0.05));
  CHECK_FALSE(writer.can_place(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.05));
  CHECK_FALSE(writer.can_place(0.0, 1e300, 0.05));
  CHECK_FALSE(writer.can_place(0.05 * 2147483647.0, 0.0, 0.05));
}
