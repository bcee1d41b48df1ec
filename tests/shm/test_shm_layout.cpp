// The C layout as documented in travd_shm.h, and the reader helper's
// acceptance rules, on hand-built segments in ordinary memory.
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "travd/travd_shm.h"

namespace {

// A valid 3 x 2 segment in 8-byte-aligned memory, sequence even.
std::vector<std::uint64_t> make_segment() {
  const std::size_t total = travd_shm_total_size(3, 2);
  std::vector<std::uint64_t> memory((total + 7) / 8, 0);
  auto* header = reinterpret_cast<travd_shm_header*>(memory.data());
  header->magic = TRAVD_SHM_MAGIC;
  header->layout_version = TRAVD_SHM_LAYOUT_VERSION;
  header->header_size = TRAVD_SHM_HEADER_SIZE;
  header->cell_size = TRAVD_SHM_CELL_SIZE;
  header->total_size = total;
  header->sequence = 4;
  header->width_cells = 3;
  header->height_cells = 2;
  header->map_sequence = 2;
  auto* cells = reinterpret_cast<travd_shm_cell*>(reinterpret_cast<unsigned char*>(memory.data()) + 192);
  for (int i = 0; i < 6; ++i) {
    cells[i] = travd_shm_cell{static_cast<std::uint8_t>(i % 4), static_cast<std::uint8_t>(40 * i),
                              static_cast<std::int16_t>(-1000 * i)};
  }
  return memory;
}

}  // namespace

TEST_CASE("shm header fields sit at the documented offsets", "[shm]") {
  CHECK(offsetof(travd_shm_header, sequence) == 24);
  CHECK(offsetof(travd_shm_header, width_cells) == 32);
  CHECK(offsetof(travd_shm_header, cell_m) == 48);
  CHECK(offsetof(travd_shm_header, robot_qw) == 120);
  CHECK(offsetof(travd_shm_header, capture_time_ns) == 128);
  CHECK(offsetof(travd_shm_header, map_sequence) == 144);
  CHECK(offsetof(travd_shm_header, count_non_traversable) == 164);
  CHECK(sizeof(travd_shm_header) == 192);
  CHECK(sizeof(travd_shm_cell) == 4);
  CHECK(offsetof(travd_shm_cell, height_mm) == 2);
  // Cells start right after the header and the sequence word is 4-aligned
  // for the 32-bit atomics.
  CHECK(travd_shm_total_size(0, 0) == TRAVD_SHM_HEADER_SIZE);
  CHECK(travd_shm_total_size(256, 100) == 192u + 4u * 25600u);
  CHECK(offsetof(travd_shm_header, sequence) % 4 == 0);
}

TEST_CASE("shm magic reads TRVD in memory on a little-endian host", "[shm]") {
  const std::uint32_t magic = TRAVD_SHM_MAGIC;
  char bytes[4];
  std::memcpy(bytes, &magic, 4);
  const std::uint16_t probe = 1;
  unsigned char low = 0;
  std::memcpy(&low, &probe, 1);
  const std::string expected = low == 1 ? "TRVD" : "DVRT";
  CHECK(std::string(bytes, 4) == expected);
}

TEST_CASE("travd_shm_read copies a stable segment byte for byte", "[shm]") {
  const auto segment = make_segment();
  std::vector<std::uint64_t> copy(segment.size(), 0xAAAAAAAAAAAAAAAAULL);
  REQUIRE(travd_shm_read(segment.data(), copy.data(), copy.size() * 8) == 0);
  CHECK(std::memcmp(segment.data(), copy.data(), travd_shm_total_size(3, 2)) == 0);
  const travd_shm_cell last = travd_shm_cell_at(copy.data(), 2, 1);
  CHECK(last.state == 1);
  CHECK(last.p_non_traversable == 200);
  CHECK(last.height_mm == -5000);
  CHECK(travd_shm_cell_at(copy.data(), 1, 0).height_mm == -1000);
}

TEST_CASE("travd_shm_read refuses segments it must not trust", "[shm]") {
  std::vector<std::uint64_t> copy(make_segment().size() + 1);
  const std::size_t copy_bytes = copy.size() * 8;
  // Applies one defect to a valid segment and reports whether a read passes.
  auto accepted_after = [&](auto&& defect) {
    auto segment = make_segment();
    defect(*reinterpret_cast<travd_shm_header*>(segment.data()), segment);
    return travd_shm_read(segment.data(), copy.data(), copy_bytes) == 0;
  };
  using Segment = std::vector<std::uint64_t>;
  CHECK(accepted_after([](travd_shm_header&, Segment&) {}));  // control: the valid segment passes
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.sequence = 5; }));  // mid-publish
  // Zero-filled, as right after ftruncate.
  CHECK_FALSE(accepted_after([](travd_shm_header&, Segment& s) { std::memset(s.data(), 0, s.size() * 8); }));
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.magic ^= 1u; }));
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.layout_version += 1; }));
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.header_size = 256; }));
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.total_size += 4; }));
  CHECK_FALSE(accepted_after([](travd_shm_header& h, Segment&) { h.width_cells = TRAVD_SHM_MAX_SIDE_CELLS + 1; }));

  const auto segment = make_segment();
  CHECK(travd_shm_read(segment.data(), copy.data(), travd_shm_total_size(3, 2)) == 0);
  CHECK(travd_shm_read(segment.data(), copy.data(), travd_shm_total_size(3, 2) - 4) == -1);
  CHECK(travd_shm_read(nullptr, copy.data(), copy_bytes) == -1);
  CHECK(travd_shm_read(segment.data(), nullptr, copy_bytes) == -1);
}
