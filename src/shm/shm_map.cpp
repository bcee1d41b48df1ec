#include "shm/shm_map.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.hpp"
#include "fuse/cell_summary.hpp"
#include "fuse/map_window.hpp"
#include "travd/travd_shm.h"
#include "travd_version.h"

namespace travd {
namespace {

constexpr std::size_t kSequenceWord = offsetof(travd_shm_header, sequence) / 4;
constexpr std::size_t kDegradedWord = offsetof(travd_shm_header, degraded_bits) / 4;
constexpr std::size_t kHeaderWords = TRAVD_SHM_HEADER_SIZE / 4;
constexpr std::size_t kHeartbeatWord = offsetof(travd_shm_header, heartbeat_ns) / 4;
static_assert(offsetof(travd_shm_header, heartbeat_ns) % 8 == 0);

[[noreturn]] void throw_errno(const std::string& name, const char* call, int error_number) {
  throw InputError(name, std::string(call) + ": " + std::strerror(error_number) + " (errno " +
                             std::to_string(error_number) + ")");
}

std::uint64_t monotonic_now_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(now.tv_nsec);
}

void store_word(travd_shm_word* words, std::size_t index, std::uint32_t value) {
  __atomic_store_n(&words[index], value, __ATOMIC_RELAXED);
}

static_assert(static_cast<int>(CellState::kUnobserved) == TRAVD_SHM_STATE_UNOBSERVED &&
              static_cast<int>(CellState::kUnknown) == TRAVD_SHM_STATE_UNKNOWN &&
              static_cast<int>(CellState::kTraversable) == TRAVD_SHM_STATE_TRAVERSABLE &&
              static_cast<int>(CellState::kNonTraversable) == TRAVD_SHM_STATE_NON_TRAVERSABLE);
static_assert(kProbability255Prior == TRAVD_SHM_PROBABILITY_PRIOR && kHeightMmNone == TRAVD_SHM_HEIGHT_NONE);

std::uint32_t pack_cell(const CellSummary& summary) {
  const travd_shm_cell cell{static_cast<std::uint8_t>(summary.state), summary.p_non_traversable_255,
                            summary.height_mm};
  std::uint32_t word = 0;
  std::memcpy(&word, &cell, sizeof word);
  return word;
}

travd_shm_header fixed_header(std::size_t size_bytes, int width_cells, int height_cells) {
  // The fields that do not change while the segment exists.
  travd_shm_header header{};
  header.magic = TRAVD_SHM_MAGIC;
  header.layout_version = TRAVD_SHM_LAYOUT_VERSION;
  header.header_size = TRAVD_SHM_HEADER_SIZE;
  header.cell_size = TRAVD_SHM_CELL_SIZE;
  header.total_size = size_bytes;
  header.width_cells = static_cast<std::uint32_t>(width_cells);
  header.height_cells = static_cast<std::uint32_t>(height_cells);
  header.writer_pid = static_cast<std::uint32_t>(getpid());
  header.writer_version = TRAVD_VERSION_WORD;
  header.liveness_max_age_ms = TRAVD_SHM_LIVENESS_MAX_AGE_MS;
  return header;
}

}  // namespace

std::string shm_name_problem(const std::string& name) {
  if (name.find('\0') != std::string::npos) return "must not contain a NUL character";
  if (name.size() < 2 || name.size() > 250 || name[0] != '/' || name.find('/', 1) != std::string::npos) {
    return "must be '/name' (one leading slash, no other, 1..249 characters), got '" + name + "'";
  }
  return {};
}

ShmMapWriter::ShmMapWriter(const ShmWriterConfig& config)
    : name_(config.name),
      width_cells_(config.width_cells),
      height_cells_(config.height_cells),
      unlink_on_destroy_(config.unlink_on_destroy) {
  if (const std::string problem = shm_name_problem(name_); !problem.empty()) {
    // Spelled with \0 for the NUL: what() is read as a C string.
    std::string printable;
    for (const char c : name_) printable += c == '\0' ? std::string("\\0") : std::string(1, c);
    throw InputError(printable, problem);
  }
  constexpr auto kMaxSide = static_cast<int>(TRAVD_SHM_MAX_SIDE_CELLS);
  if (width_cells_ < 1 || height_cells_ < 1 || width_cells_ > kMaxSide || height_cells_ > kMaxSide) {
    throw InputError(name_, "window must be 1.." + std::to_string(kMaxSide) + " cells per side, got " +
                                std::to_string(width_cells_) + " x " + std::to_string(height_cells_));
  }
  size_bytes_ = travd_shm_total_size(static_cast<std::uint32_t>(width_cells_), static_cast<std::uint32_t>(height_cells_));
  summaries_.assign(static_cast<std::size_t>(width_cells_) * static_cast<std::size_t>(height_cells_), CellSummary{});
  staging_.assign(summaries_.size(), 0);

  // A segment left by an earlier daemon is replaced, never resized in place:
  // shrinking a segment that a reader maps would kill the reader with SIGBUS.
  if (shm_unlink(name_.c_str()) != 0 && errno != ENOENT) throw_errno(name_, "shm_unlink (old segment)", errno);
  fd_ = shm_open(name_.c_str(), O_RDWR | O_CREAT | O_EXCL, config.mode);
  if (fd_ < 0) throw_errno(name_, "shm_open", errno);
  auto fail = [&](const char* call) {
    const int error_number = errno;
    if (base_ != nullptr) munmap(base_, size_bytes_);
    close(fd_);
    shm_unlink(name_.c_str());
    throw_errno(name_, call, error_number);
  };
  // shm_open applied the umask; the configured mode is what readers rely on.
  if (fchmod(fd_, config.mode) != 0) fail("fchmod");
  if (ftruncate(fd_, static_cast<off_t>(size_bytes_)) != 0) fail("ftruncate");
  // tmpfs allocates pages on first touch; a full /dev/shm would then kill the
  // daemon with SIGBUS in publish(). Reserving them now turns that into a
  // start-up error.
  if (const int error_number = posix_fallocate(fd_, 0, static_cast<off_t>(size_bytes_)); error_number != 0) {
    errno = error_number;
    fail("posix_fallocate");
  }
  void* base = mmap(nullptr, size_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  if (base == MAP_FAILED) fail("mmap");
  base_ = base;

  // Fill the segment once so readers see a valid, empty window before the
  // first map: every cell unobserved, map_sequence 0.
  travd_shm_header header = fixed_header(size_bytes_, width_cells_, height_cells_);
  header.robot_qw = 1.0;
  header.count_unobserved = header.width_cells * header.height_cells;
  header.heartbeat_ns = monotonic_now_ns();  // alive, though no map yet
  begin_write();
  auto* words = static_cast<travd_shm_word*>(base_);
  const auto* header_words = reinterpret_cast<const travd_shm_word*>(&header);
  for (std::size_t i = 0; i < kHeaderWords; ++i) {
    if (i != kSequenceWord) store_word(words, i, header_words[i]);
  }
  const std::uint32_t unobserved = pack_cell(CellSummary{});
  const std::size_t cells = static_cast<std::size_t>(width_cells_) * static_cast<std::size_t>(height_cells_);
  for (std::size_t i = 0; i < cells; ++i) store_word(words, kHeaderWords + i, unobserved);
  end_write();
}

ShmMapWriter::~ShmMapWriter() {
  begin_write();
  store_word(static_cast<travd_shm_word*>(base_), kDegradedWord,
             last_degraded_bits_ | TRAVD_SHM_DEGRADED_WRITER_STOPPED);
  end_write();
  munmap(base_, size_bytes_);
  if (unlink_on_destroy_) {
    // Only our own segment: a newer daemon may have replaced the name.
    struct stat ours {}, named {};
    const int named_fd = shm_open(name_.c_str(), O_RDONLY, 0);
    if (named_fd >= 0) {
      if (fstat(fd_, &ours) == 0 && fstat(named_fd, &named) == 0 && ours.st_dev == named.st_dev &&
          ours.st_ino == named.st_ino) {
        shm_unlink(name_.c_str());
      }
      close(named_fd);
    }
  }
  close(fd_);
}

void ShmMapWriter::begin_write() {
  auto* words = static_cast<travd_shm_word*>(base_);
  ++sequence_;  // odd: readers that start now, or overlap, retry
  __atomic_store_n(&words[kSequenceWord], sequence_, __ATOMIC_RELAXED);
  // Keeps the payload stores after the odd value (a release store would not).
  __atomic_thread_fence(__ATOMIC_RELEASE);
}

void ShmMapWriter::end_write() {
  auto* words = static_cast<travd_shm_word*>(base_);
  ++sequence_;  // even: payload complete
  __atomic_store_n(&words[kSequenceWord], sequence_, __ATOMIC_RELEASE);
}

void ShmMapWriter::heartbeat() noexcept {
  // Only the heartbeat words change: the map, its sequence and its bits stay.
  const std::uint64_t now_ns = monotonic_now_ns();
  std::uint32_t halves[2];
  std::memcpy(halves, &now_ns, sizeof halves);
  auto* words = static_cast<travd_shm_word*>(base_);
  begin_write();
  store_word(words, kHeartbeatWord, halves[0]);
  store_word(words, kHeartbeatWord + 1, halves[1]);
  end_write();
}

bool ShmMapWriter::can_place(double centre_x_m, double centre_y_m, double cell_m) const noexcept {
  return place_window(cell_m, Eigen::Vector2d(centre_x_m, centre_y_m), width_cells_, height_cells_).exact;
}

void ShmMapWriter::publish(const TraversabilityMap& map, double centre_x_m, double centre_y_m,
                           const RobotPose& pose, std::uint64_t capture_time_ns, std::uint32_t degraded_bits) {
  const double cell_m = map.cell_m();
  const WindowPlacement window = place_window(cell_m, Eigen::Vector2d(centre_x_m, centre_y_m), width_cells_,
                                              height_cells_);
  // A saturated window would not be centred on the robot: a controller must
  // not take it for the map around the robot.
  if (!window.exact) {
    throw InputError(name_, "publish: window centre (" + std::to_string(centre_x_m) + ", " +
                                std::to_string(centre_y_m) + ") m is not finite or out of the map's index range");
  }
  const std::int32_t origin_ix = window.min_ix;
  const std::int32_t origin_iy = window.min_iy;

  travd_shm_header header = fixed_header(size_bytes_, width_cells_, height_cells_);
  header.degraded_bits = degraded_bits;
  header.origin_ix = origin_ix;
  header.origin_iy = origin_iy;
  header.cell_m = cell_m;
  header.origin_x_m = static_cast<double>(origin_ix) * cell_m;
  header.origin_y_m = static_cast<double>(origin_iy) * cell_m;
  header.robot_x_m = pose.position_m.x();
  header.robot_y_m = pose.position_m.y();
  header.robot_z_m = pose.position_m.z();
  header.robot_qx = pose.orientation.x();
  header.robot_qy = pose.orientation.y();
  header.robot_qz = pose.orientation.z();
  header.robot_qw = pose.orientation.w();
  header.pose_state = pose.pose_state;
  header.capture_time_ns = capture_time_ns;
  header.map_sequence = map_sequence_ + 1;

  // Cells are computed into the private staging buffer first, so the
  // seqlock's odd window covers only a word copy (tens of microseconds for
  // 256 x 256) instead of the map look-ups (milliseconds): readers rarely
  // have to retry.
  std::uint32_t counts[4] = {0, 0, 0, 0};
  summarize_window(map, origin_ix, origin_iy, width_cells_, summaries_);
  for (std::size_t i = 0; i < summaries_.size(); ++i) {
    ++counts[static_cast<std::size_t>(summaries_[i].state)];
    staging_[i] = pack_cell(summaries_[i]);
  }
  header.count_unobserved = counts[TRAVD_SHM_STATE_UNOBSERVED];
  header.count_unknown = counts[TRAVD_SHM_STATE_UNKNOWN];
  header.count_traversable = counts[TRAVD_SHM_STATE_TRAVERSABLE];
  header.count_non_traversable = counts[TRAVD_SHM_STATE_NON_TRAVERSABLE];
  header.publish_time_ns = monotonic_now_ns();
  header.heartbeat_ns = header.publish_time_ns;

  auto* words = static_cast<travd_shm_word*>(base_);
  const auto* header_words = reinterpret_cast<const travd_shm_word*>(&header);
  begin_write();
  for (std::size_t i = 0; i < kHeaderWords; ++i) {
    if (i != kSequenceWord) store_word(words, i, header_words[i]);
  }
  for (std::size_t i = 0; i < staging_.size(); ++i) store_word(words, kHeaderWords + i, staging_[i]);
  end_write();
  ++map_sequence_;
  last_degraded_bits_ = degraded_bits;
}

}  // namespace travd
