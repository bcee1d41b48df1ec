// Fuzz target: the UDP map receiver (udp/map_reassembler: MapReassembler::feed,
// and through it udp/map_wire: parse_datagram), fed a stream of datagrams.
//
// Input: records "length (u16 LE), flag byte, length bytes". Flag bit 0 set:
// the harness writes the right CRC into the datagram (at
// TRAVD_UDP_CRC32_OFFSET) so the fuzzer reaches the layout checks and the
// reassembly behind the CRC.
// Properties: no crash or overrun whatever the headers claim; every datagram
// is counted exactly once by its result (rejected = the rejection counters,
// ignored = stale + duplicates, completed = maps_completed); a completed map
// has width x height cells; parse_datagram's cells view lies inside the
// datagram and holds cell_count cells.
#include <cstring>
#include <vector>

#include "fuzz_support.hpp"
#include "udp/map_reassembler.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd::udp;
  // Small enough that a header claiming a huge window costs the fuzzer
  // nothing; the cap itself is part of what is tested.
  MapReassembler reassembler(1u << 16);
  std::uint64_t rejected = 0, ignored = 0, completed = 0, fed = 0;
  std::size_t at = 0;
  std::vector<std::uint8_t> datagram;
  while (at + 3 <= size) {
    const std::size_t length = std::min<std::size_t>(data[at] | (std::size_t{data[at + 1]} << 8), size - at - 3);
    const bool fix_crc = (data[at + 2] & 1u) != 0;
    datagram.assign(data + at + 3, data + at + 3 + length);
    at += 3 + length;
    if (fix_crc && datagram.size() >= kMinHeaderBytes) {
      const std::uint32_t crc = datagram_crc(datagram);
      for (std::size_t i = 0; i < 4; ++i) datagram[TRAVD_UDP_CRC32_OFFSET + i] = static_cast<std::uint8_t>(crc >> (8u * i));
    }
    DatagramHeader header;
    std::span<const std::uint8_t> cells;
    if (parse_datagram(datagram, header, cells) == DatagramStatus::kOk) {
      FUZZ_CHECK(cells.data() >= datagram.data() && cells.data() + cells.size() == datagram.data() + datagram.size());
      FUZZ_CHECK(cells.size() == static_cast<std::size_t>(header.cell_count) * kCellBytes);
    }
    ++fed;
    switch (reassembler.feed(datagram)) {
      case MapReassembler::Result::kRejected: ++rejected; break;
      case MapReassembler::Result::kIgnored: ++ignored; break;
      case MapReassembler::Result::kAccepted: break;
      case MapReassembler::Result::kCompleted: {
        ++completed;
        const ReceivedMap& map = reassembler.last_map();
        FUZZ_CHECK(map.cells.size() == static_cast<std::size_t>(map.width_cells) * map.height_cells);
        const auto per_state = map.cells_per_state();
        FUZZ_CHECK(per_state[0] + per_state[1] + per_state[2] + per_state[3] == map.cells.size());
        break;
      }
    }
  }
  const ReassemblyCounters& c = reassembler.counters();
  FUZZ_CHECK(c.datagrams == fed);
  FUZZ_CHECK(c.rejected() == rejected);
  FUZZ_CHECK(c.stale + c.duplicates == ignored);
  FUZZ_CHECK(c.maps_completed == completed);
  return 0;
}
