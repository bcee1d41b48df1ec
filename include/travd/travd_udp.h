/* travd UDP map output: the datagram layout the motor controller decodes.
 *
 * Purpose: travd sends a robot-centred window of its traversability map to a
 * motor controller over UDP. This header is the wire contract, written in C
 * so firmware can include it unchanged; travd's own encoder and decoder
 * (src/udp/udp_map.hpp) are checked against it.
 *
 * Contract:
 * - One map update (one "sequence") is split into chunk_count datagrams of at
 *   most TRAVD_UDP_MAX_DATAGRAM_BYTES of UDP payload, so nothing is
 *   IP-fragmented on a 1500-byte MTU (1500 - 20 IPv4 - 8 UDP = 1472). A lost
 *   datagram loses only its map update; receivers drop incomplete sequences.
 * - Every datagram = header (header_size bytes) + cell_count cells.
 * - Every multi-byte field is LITTLE-ENDIAN on the wire. On a little-endian
 *   host the structs below overlay the bytes exactly (all fields are
 *   naturally aligned, no padding; the static asserts prove it). A big-endian
 *   receiver must assemble the fields from bytes at the listed offsets.
 * - crc32 is CRC-32/IEEE 802.3 (reflected polynomial 0xEDB88320, initial value
 *   0xFFFFFFFF, final XOR 0xFFFFFFFF; check value of "123456789" is
 *   0xCBF43926) over the whole datagram (header with the crc32 field set to
 *   zero, then the cells). A datagram whose CRC does not match is discarded.
 * - A receiver accepts version == TRAVD_UDP_VERSION and any
 *   header_size >= TRAVD_UDP_MIN_HEADER_BYTES (cells start at header_size),
 *   so fields may be appended to the header without breaking old receivers.
 *   travd sends TRAVD_UDP_HEADER_BYTES (72: the 64 bytes of the first
 *   version-1 header, then pose_state and a reserved word, which keeps the
 *   struct a multiple of its 8-byte alignment); a field beyond a datagram's
 *   header_size reads as 0 ("not reported").
 *
 * Header, byte by byte (offset, size, type, field):
 *    0  4  u32  magic                 TRAVD_UDP_MAGIC (bytes 'T' 'V' 'D' 'U')
 *    4  2  u16  version               TRAVD_UDP_VERSION
 *    6  2  u16  header_size           bytes before the first cell (>= 64; travd sends 72)
 *    8  8  u64  map_sequence          increases by 1 per map travd publishes
 *                                     (gaps = updates not sent: decimation/drops)
 *   16  8  u64  capture_timestamp_ns  capture time of the newest depth frame in
 *                                     the update, ns, as the daemon passes it
 *                                     (the shm output uses the travd host's
 *                                     CLOCK_MONOTONIC: on another machine only
 *                                     differences between maps are meaningful)
 *   24  2  u16  chunk_index           0 .. chunk_count-1
 *   26  2  u16  chunk_count           datagrams in this sequence (>= 1)
 *   28  2  u16  window_width_cells    columns (map x)
 *   30  2  u16  window_height_cells   rows (map y)
 *   32  2  u16  cell_size_mm          edge of a square cell
 *   34  2  u16  cell_format           TRAVD_UDP_CELL_FORMAT_STATE_P_HEIGHT
 *   36  4  i32  origin_x_mm           map-frame x of the window's min corner
 *   40  4  i32  origin_y_mm           map-frame y of the window's min corner
 *   44  4  u32  first_cell_index      window index of the first cell carried
 *   48  4  u32  cell_count            cells carried (>= 1)
 *   52  4  u32  degraded_bits         travd's degraded-mode flags, passed through
 *                                     (0 = healthy; same word and bits as
 *                                     degraded_bits of the shm output)
 *   56  4  u32  crc32                 see above
 *   60  4  u32  stream_id             random per sender start; a change means
 *                                     travd restarted and sequences restart
 *   64  4  u32  pose_state            how travd placed the frames behind this map:
 *                                     status, reason, weak axes, source
 *                                     (travd_pose_state.h; the shm header's word)
 *   68  4  u32  reserved              zero
 *   72                                (end of the header travd sends)
 *
 * Window and cells:
 * - Window cell (column c, row r) has window index r * window_width_cells + c
 *   and covers map x in [origin_x_mm + c * cell_size_mm,
 *   origin_x_mm + (c + 1) * cell_size_mm) mm, likewise y with r. Row 0 is the
 *   MINIMUM y (unlike an image). The robot is in cell (width / 2, height / 2).
 * - Chunks carry consecutive index ranges in chunk order: chunk 0 starts at
 *   0, chunk k+1 starts where chunk k ends, the last one ends at
 *   width * height. Every chunk but the last carries
 *   TRAVD_UDP_CELLS_PER_DATAGRAM cells; receivers should rely only on
 *   first_cell_index and cell_count.
 * - Each cell is 4 bytes (struct travd_udp_cell):
 *     0  1  u8   state               enum travd_udp_cell_state
 *     1  1  u8   p_non_traversable   round(255 * P(non-traversable));
 *                                    TRAVD_UDP_PROBABILITY_PRIOR (128) when
 *                                    unobserved
 *     2  2  i16  height_mm           fused height of the surface the robot
 *                                    would stand on (map z): a robust running
 *                                    estimate over every frame that saw the
 *                                    cell's column whole (not cut by the image
 *                                    border), of its highest cell below the
 *                                    first gap taller than the robot; saturated
 *                                    to +-32767; TRAVD_UDP_HEIGHT_NONE
 *                                    (INT16_MIN) when unobserved or never seen
 *                                    whole. As in travd_shm.h.
 *   This is the cell of the shared-memory output (travd_shm.h, travd_shm_cell)
 *   byte for byte, so a controller can use either transport with one decoder.
 */
#ifndef TRAVD_UDP_H
#define TRAVD_UDP_H

#include <stddef.h>
#include <stdint.h>

#include "travd_pose_state.h"

#define TRAVD_UDP_MAGIC 0x55445654u /* "TVDU" as little-endian bytes */
#define TRAVD_UDP_VERSION 1u
#define TRAVD_UDP_MIN_HEADER_BYTES 64u /* what a receiver needs: the first version-1 header */
#define TRAVD_UDP_HEADER_BYTES 72u     /* what travd sends: + pose_state, reserved */
#define TRAVD_UDP_CELL_BYTES 4u
#define TRAVD_UDP_MAX_DATAGRAM_BYTES 1472u
#define TRAVD_UDP_CELLS_PER_DATAGRAM \
  ((TRAVD_UDP_MAX_DATAGRAM_BYTES - TRAVD_UDP_HEADER_BYTES) / TRAVD_UDP_CELL_BYTES) /* 350 */
#define TRAVD_UDP_CELL_FORMAT_STATE_P_HEIGHT 1u
#define TRAVD_UDP_CRC32_OFFSET 56u
#define TRAVD_UDP_PROBABILITY_PRIOR 128u /* round(255 * 0.5), for unobserved cells */
#define TRAVD_UDP_HEIGHT_NONE INT16_MIN  /* height_mm of unobserved cells */

enum travd_udp_cell_state {
  TRAVD_UDP_CELL_UNOBSERVED = 0,     /* never seen: treat as an obstacle when planning */
  TRAVD_UDP_CELL_UNKNOWN = 1,        /* seen, but belief within the unknown band of 0.5 */
  TRAVD_UDP_CELL_TRAVERSABLE = 2,
  TRAVD_UDP_CELL_NON_TRAVERSABLE = 3
};

struct travd_udp_header {
  uint32_t magic;
  uint16_t version;
  uint16_t header_size;
  uint64_t map_sequence;
  uint64_t capture_timestamp_ns;
  uint16_t chunk_index;
  uint16_t chunk_count;
  uint16_t window_width_cells;
  uint16_t window_height_cells;
  uint16_t cell_size_mm;
  uint16_t cell_format;
  int32_t origin_x_mm;
  int32_t origin_y_mm;
  uint32_t first_cell_index;
  uint32_t cell_count;
  uint32_t degraded_bits;
  uint32_t crc32;
  uint32_t stream_id;
  uint32_t pose_state;
  uint32_t reserved;
};

struct travd_udp_cell {
  uint8_t state;
  uint8_t p_non_traversable;
  int16_t height_mm;
};

#ifdef __cplusplus
#define TRAVD_UDP_STATIC_ASSERT(condition, message) static_assert(condition, message)
#else
#define TRAVD_UDP_STATIC_ASSERT(condition, message) _Static_assert(condition, message)
#endif

TRAVD_UDP_STATIC_ASSERT(sizeof(struct travd_udp_header) == TRAVD_UDP_HEADER_BYTES, "header is 72 bytes");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, magic) == 0, "magic at 0");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, version) == 4, "version at 4");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, header_size) == 6, "header_size at 6");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, map_sequence) == 8, "map_sequence at 8");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, capture_timestamp_ns) == 16, "timestamp at 16");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, chunk_index) == 24, "chunk_index at 24");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, chunk_count) == 26, "chunk_count at 26");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, window_width_cells) == 28, "width at 28");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, window_height_cells) == 30, "height at 30");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, cell_size_mm) == 32, "cell_size_mm at 32");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, cell_format) == 34, "cell_format at 34");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, origin_x_mm) == 36, "origin_x_mm at 36");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, origin_y_mm) == 40, "origin_y_mm at 40");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, first_cell_index) == 44, "first_cell_index at 44");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, cell_count) == 48, "cell_count at 48");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, degraded_bits) == 52, "degraded_bits at 52");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, crc32) == TRAVD_UDP_CRC32_OFFSET, "crc32 at 56");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, stream_id) == 60, "stream_id at 60");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, pose_state) == 64, "pose_state at 64");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_header, reserved) == 68, "reserved at 68");
TRAVD_UDP_STATIC_ASSERT(sizeof(struct travd_udp_cell) == TRAVD_UDP_CELL_BYTES, "cell is 4 bytes");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_cell, p_non_traversable) == 1, "p at 1");
TRAVD_UDP_STATIC_ASSERT(offsetof(struct travd_udp_cell, height_mm) == 2, "height_mm at 2");
TRAVD_UDP_STATIC_ASSERT(TRAVD_UDP_HEADER_BYTES + TRAVD_UDP_CELLS_PER_DATAGRAM * TRAVD_UDP_CELL_BYTES <=
                            TRAVD_UDP_MAX_DATAGRAM_BYTES,
                        "a full datagram fits a 1500-byte MTU unfragmented");

#endif /* TRAVD_UDP_H */
