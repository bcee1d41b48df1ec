// Test support for the shared-memory map: unique segment names and a reader
// that uses only the public C header, as a controller would.
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "travd/travd_shm.h"

namespace travd::test {

// Unique per process and per call, so parallel ctest runs never share a segment.
inline std::string unique_shm_name(const std::string& tag) {
  static int counter = 0;
  return "/travd_test_" + tag + "_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
}

class ShmReader {
 public:
  explicit ShmReader(const std::string& name) {
    const int fd = shm_open(name.c_str(), O_RDONLY, 0);
    if (fd < 0) throw std::runtime_error("shm_open " + name);
    struct stat info {};
    fstat(fd, &info);
    size_ = static_cast<std::size_t>(info.st_size);
    base_ = mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd, 0);
    close(fd);
    if (base_ == MAP_FAILED) throw std::runtime_error("mmap " + name);
    copy_.resize((size_ + 7) / 8);
  }
  ~ShmReader() { munmap(base_, size_); }
  ShmReader(const ShmReader&) = delete;
  ShmReader& operator=(const ShmReader&) = delete;

  // Nothing writes concurrently in the single-process tests, so one attempt
  // must succeed; false means the segment is not a valid map.
  bool read() { return travd_shm_read(base_, copy_.data(), size_) == 0; }
  [[nodiscard]] const travd_shm_header& header() const {
    return *reinterpret_cast<const travd_shm_header*>(copy_.data());
  }
  [[nodiscard]] travd_shm_cell cell(std::uint32_t column, std::uint32_t row) const {
    return travd_shm_cell_at(copy_.data(), column, row);
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] const void* base() const { return base_; }

 private:
  void* base_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::uint64_t> copy_;  // 8-byte aligned, as travd_shm_read requires
};

}  // namespace travd::test
