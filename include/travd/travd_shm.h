/*
 * travd_shm.h - the traversability map that travd publishes in POSIX shared
 * memory for the robot's motion controller (public C99 header; no C++, no
 * Boost, no travd library needed to read it).
 *
 * Purpose: a controller maps the segment (shm_open(name, O_RDONLY) + mmap of
 * the fstat() size, PROT_READ) and calls travd_shm_read() to take a consistent
 * private copy of the latest robot-centred window of the map. The daemon never
 * waits for readers and readers never block the daemon: a seqlock, not a
 * mutex, so a controller that stalls or dies cannot stall map updates.
 *
 * Contract:
 *  - One writer (the daemon); any number of readers in other processes.
 *  - The segment is sized once, when the writer starts (ftruncate), and never
 *    changes size while it exists. A restarted daemon unlinks the old segment
 *    and creates a new one under the same name, so a reader that still has the
 *    old one mapped keeps valid (stale) memory and never gets SIGBUS; it should
 *    reopen the name when the writer is no longer live (below) and the name
 *    then refers to another segment (compare fstat's st_dev/st_ino of a
 *    fresh shm_open(name) with the mapped one's, or writer_pid).
 *
 * Liveness rule (what a controller must check before trusting a map; a
 * daemon killed with SIGKILL cannot set WRITER_STOPPED, so its last map
 * would otherwise look current forever):
 *  - The writer advances heartbeat_ns (CLOCK_MONOTONIC) with every publish
 *    and at least every TRAVD_SHM_HEARTBEAT_PERIOD_MS without one (no new
 *    frames, a stale camera), for as long as its publishing thread runs.
 *  - The map is live only while WRITER_STOPPED is clear and
 *      now - heartbeat_ns <= liveness_max_age_ms (the writer's statement;
 *      TRAVD_SHM_LIVENESS_MAX_AGE_MS when 0).
 *    Past that age, treat the map as stale: the writer died, hangs or was
 *    stopped (SIGSTOP); stop relying on it and look for a new segment.
 *  - heartbeat_ns == 0 means a writer that does not report a heartbeat
 *    (an older travd of the same layout); fall back to publish_time_ns.
 *  - writer_pid is a hint on top, not the rule: kill(writer_pid, 0) failing
 *    with ESRCH says the writer is gone at once, without waiting for the
 *    age; EPERM means it exists. A pid can be reused and means nothing
 *    across pid namespaces, so a live pid never overrules a stale heartbeat.
 *  travd_shm_liveness() below applies the rule to a copy.
 *  - Host byte order and native alignment: the segment never leaves the
 *    machine. On a little-endian host the first four bytes read "TRVD".
 *  - All times are CLOCK_MONOTONIC nanoseconds (immune to NTP/manual clock
 *    steps), so a controller computes the map's age as
 *    clock_gettime(CLOCK_MONOTONIC) - capture_time_ns.
 *  - map_sequence is 0 until the first map is published, then 1, 2, ...
 *
 * Seqlock protocol (the `sequence` word; even = stable, odd = being written):
 *  writer: sequence := odd (relaxed); release fence; payload stores (relaxed
 *          32-bit atomic words); sequence := even (release).
 *          (The release fence after the odd store matters: a release *store*
 *          of the odd value would order only the stores before it, and on
 *          weakly ordered CPUs such as ARM the payload stores could become
 *          visible before the odd value.)
 *  reader: s1 := sequence (acquire); reject odd; copy the payload (relaxed
 *          32-bit atomic loads); acquire fence; s2 := sequence (relaxed);
 *          accept only if s1 == s2. travd_shm_read() below does exactly this,
 *          so controllers need not reimplement it.
 *  The sequence is 32 bits because a 32-bit atomic is lock-free on every CPU
 *  a controller may run on (including 32-bit ARM); it would take 2^31
 *  publishes during one copy for a wrap to fool a reader.
 *
 * Layout: a 192-byte header (travd_shm_header, byte by byte below), then
 * width_cells * height_cells cells of 4 bytes (travd_shm_cell), row-major:
 * cell (column c, row r) is at byte header_size + 4 * (r * width_cells + c).
 * Row 0 is the LOWEST y (unlike an image or map_server PGM, whose row 0 is
 * the top), column 0 the lowest x, so cell (c, r) covers map-frame
 *   x in [origin_x_m + c * cell_m, origin_x_m + (c + 1) * cell_m)
 *   y in [origin_y_m + r * cell_m, origin_y_m + (r + 1) * cell_m)
 * and is the daemon's map cell (origin_ix + c, origin_iy + r). The window is
 * centred on the robot and its origin is snapped to the map's cell grid
 * (origin_x_m == origin_ix * cell_m), so window cells are map cells, not
 * resampled ones.
 *
 * Why 4 bytes per cell: a 256 x 256 window (10 m at 4 cm) is 256 KiB, which a
 * reader copies in tens of microseconds; that keeps the seqlock's retry
 * window short. The state is published next to the probability because the
 * unknown band is a daemon configuration value that controllers should not
 * have to know; the probability is for controllers that want their own
 * cost. 8 bits of probability (steps of 1/255) are finer than the daemon's
 * clamp range [0.12, 0.97] needs. Height in signed millimetres covers
 * +/-32.767 m around the map origin (saturating beyond) at a resolution well
 * below the 4 cm grid; INT16_MIN means "no height".
 *
 * Header, byte by byte (offset, size, type, field):
 *     0   4  uint32  magic            TRAVD_SHM_MAGIC
 *     4   4  uint32  layout_version   TRAVD_SHM_LAYOUT_VERSION
 *     8   4  uint32  header_size      192 (cells start here)
 *    12   4  uint32  cell_size        4 (bytes per travd_shm_cell)
 *    16   8  uint64  total_size       header_size + cell_size * width * height
 *    24   4  uint32  sequence         seqlock word (even stable, odd writing)
 *    28   4  uint32  degraded_bits    0 = healthy; else TRAVD_SHM_DEGRADED_*
 *    32   4  uint32  width_cells      columns (x)
 *    36   4  uint32  height_cells     rows (y)
 *    40   4  int32   origin_ix        map cell index of column 0
 *    44   4  int32   origin_iy        map cell index of row 0
 *    48   8  double  cell_m           cell edge, metres
 *    56   8  double  origin_x_m       lower-left corner of cell (0, 0), map frame
 *    64   8  double  origin_y_m
 *    72   8  double  robot_x_m        robot position, map frame, metres
 *    80   8  double  robot_y_m
 *    88   8  double  robot_z_m
 *    96   8  double  robot_qx         robot orientation, unit quaternion, map
 *   104   8  double  robot_qy           frame, stored x, y, z, w (ROS order;
 *   112   8  double  robot_qz           Eigen's constructor takes w first)
 *   120   8  double  robot_qw
 *   128   8  uint64  capture_time_ns  CLOCK_MONOTONIC time of the depth frame
 *   136   8  uint64  publish_time_ns  CLOCK_MONOTONIC time the writer published
 *   144   8  uint64  map_sequence     publishes so far (0 = nothing yet)
 *   152   4  uint32  count_unobserved cells per state in this window
 *   156   4  uint32  count_unknown
 *   160   4  uint32  count_traversable
 *   164   4  uint32  count_non_traversable
 *   168   4  uint32  writer_pid       process id of the daemon
 *   172   4  uint32  pose_state       how the robot pose was obtained: status,
 *                                     reason, weak axes, source (travd_pose_state.h);
 *                                     0 = not reported
 *   176   8  uint64  heartbeat_ns     CLOCK_MONOTONIC time the writer last
 *                                     showed it lives (0 = not reported)
 *   184   4  uint32  liveness_max_age_ms the writer's stated maximum age of
 *                                     heartbeat_ns (0 = not reported)
 *   188   4  uint32  writer_version   the writer's travd version, major << 16 |
 *                                     minor << 8 | patch (0.1.0 = 0x000100);
 *                                     0 = not reported (an older writer)
 *   192               end of header
 *
 * Cell, byte by byte:
 *     0   1  uint8   state            TRAVD_SHM_STATE_*
 *     1   1  uint8   p_non_traversable round(255 * P(non-traversable));
 *                                     TRAVD_SHM_PROBABILITY_PRIOR when unobserved
 *     2   2  int16   height_mm        fused surface height, map frame (below);
 *                                     TRAVD_SHM_HEIGHT_NONE when unobserved or
 *                                     never seen whole
 *
 * What height_mm is: the height of the surface the robot would stand on in
 * the cell (the highest point of its column below the first free gap taller
 * than the robot: under a table it is the floor, at a wall the wall's top as
 * far as seen), fused over every frame that saw the column whole (a column
 * cut by the image border is left out: its top may lie beyond the image).
 * The fusion is a robust running estimate (a bounded-influence update: one
 * frame moves it by at most a few cm / frames-seen, so a flying pixel or a
 * single frame that saw only a table top above the floor barely moves it;
 * after 16 frames old samples fade geometrically, so it follows a changed
 * world). It is what travd's height rules compare: a cell whose height
 * differs by more than the step limit from a neighbour within the step
 * radius reads TRAVD_SHM_STATE_NON_TRAVERSABLE, and then p_non_traversable
 * is at least the daemon's upper clamp (so the two agree), although no single
 * frame saw both sides. travd also keeps the heights' spread (the typical
 * disagreement between frames) per cell; it is not published.
 */
#ifndef TRAVD_TRAVD_SHM_H
#define TRAVD_TRAVD_SHM_H

#include <stddef.h>
#include <stdint.h>

#include "travd_pose_state.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TRAVD_SHM_MAGIC 0x44565254u /* bytes 'T' 'R' 'V' 'D' on little-endian */
#define TRAVD_SHM_LAYOUT_VERSION 1u
#define TRAVD_SHM_HEADER_SIZE 192u
#define TRAVD_SHM_CELL_SIZE 4u
/* Largest window side the writer accepts (a 8192^2 window is 256 MiB). */
#define TRAVD_SHM_MAX_SIDE_CELLS 8192u

/* The liveness rule's figures (see the top of this file). The writer beats
 * every 100 ms (its publishing thread wakes at least that often); the stated
 * maximum age leaves a loaded machine room to be late by several beats. */
#define TRAVD_SHM_HEARTBEAT_PERIOD_MS 100u
#define TRAVD_SHM_LIVENESS_MAX_AGE_MS 1000u

/* travd_shm_cell.state: the daemon's classification of the cell. */
#define TRAVD_SHM_STATE_UNOBSERVED 0u      /* never seen */
#define TRAVD_SHM_STATE_UNKNOWN 1u         /* seen, but evidence undecided */
#define TRAVD_SHM_STATE_TRAVERSABLE 2u
#define TRAVD_SHM_STATE_NON_TRAVERSABLE 3u

#define TRAVD_SHM_PROBABILITY_PRIOR 128u /* round(255 * 0.5) */
#define TRAVD_SHM_HEIGHT_NONE INT16_MIN

/* degraded_bits: why the map should be trusted less. Bits 0..15 are set by
 * the daemon's pipeline; bit 31 by the writer itself. */
#define TRAVD_SHM_DEGRADED_INPUT_STALE (1u << 0)     /* depth frames late or missing */
#define TRAVD_SHM_DEGRADED_POSE_UNRELIABLE (1u << 1) /* pose/IMU lost or suspect */
#define TRAVD_SHM_DEGRADED_TRUNCATED_VIEW (1u << 2)  /* view truncated near the robot */
#define TRAVD_SHM_DEGRADED_OVERRUN (1u << 3)         /* processing behind real time */
/* The robot's pose could not place the window (non-finite, or beyond the map's
 * index range): the window stays where the robot last was placeable, with
 * robot_* from then, and does not follow the robot. */
#define TRAVD_SHM_DEGRADED_WINDOW_HELD (1u << 4)
#define TRAVD_SHM_DEGRADED_WRITER_STOPPED (1u << 31) /* daemon shut down; map frozen */

typedef struct travd_shm_header {
  uint32_t magic;
  uint32_t layout_version;
  uint32_t header_size;
  uint32_t cell_size;
  uint64_t total_size;
  uint32_t sequence;
  uint32_t degraded_bits;
  uint32_t width_cells;
  uint32_t height_cells;
  int32_t origin_ix;
  int32_t origin_iy;
  double cell_m;
  double origin_x_m;
  double origin_y_m;
  double robot_x_m;
  double robot_y_m;
  double robot_z_m;
  double robot_qx;
  double robot_qy;
  double robot_qz;
  double robot_qw;
  uint64_t capture_time_ns;
  uint64_t publish_time_ns;
  uint64_t map_sequence;
  uint32_t count_unobserved;
  uint32_t count_unknown;
  uint32_t count_traversable;
  uint32_t count_non_traversable;
  uint32_t writer_pid;
  uint32_t pose_state;
  uint64_t heartbeat_ns;
  uint32_t liveness_max_age_ms;
  uint32_t writer_version;
} travd_shm_header;

typedef struct travd_shm_cell {
  uint8_t state;
  uint8_t p_non_traversable;
  int16_t height_mm;
} travd_shm_cell;

/* C99 has no _Static_assert; a negative array size stops the build instead. */
#if defined(__cplusplus)
#define TRAVD_SHM_STATIC_ASSERT(cond, tag) static_assert(cond, #tag)
#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
#define TRAVD_SHM_STATIC_ASSERT(cond, tag) _Static_assert(cond, #tag)
#else
#define TRAVD_SHM_STATIC_ASSERT(cond, tag) typedef char travd_shm_assert_##tag[(cond) ? 1 : -1]
#endif

TRAVD_SHM_STATIC_ASSERT(sizeof(double) == 8, double_is_64_bit);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, magic) == 0, off_magic);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, layout_version) == 4, off_layout_version);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, header_size) == 8, off_header_size);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, cell_size) == 12, off_cell_size);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, total_size) == 16, off_total_size);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, sequence) == 24, off_sequence);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, degraded_bits) == 28, off_degraded_bits);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, width_cells) == 32, off_width_cells);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, height_cells) == 36, off_height_cells);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, origin_ix) == 40, off_origin_ix);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, origin_iy) == 44, off_origin_iy);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, cell_m) == 48, off_cell_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, origin_x_m) == 56, off_origin_x_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, origin_y_m) == 64, off_origin_y_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_x_m) == 72, off_robot_x_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_y_m) == 80, off_robot_y_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_z_m) == 88, off_robot_z_m);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_qx) == 96, off_robot_qx);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_qy) == 104, off_robot_qy);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_qz) == 112, off_robot_qz);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, robot_qw) == 120, off_robot_qw);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, capture_time_ns) == 128, off_capture_time_ns);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, publish_time_ns) == 136, off_publish_time_ns);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, map_sequence) == 144, off_map_sequence);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, count_unobserved) == 152, off_count_unobserved);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, count_unknown) == 156, off_count_unknown);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, count_traversable) == 160, off_count_traversable);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, count_non_traversable) == 164, off_count_non_traversable);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, writer_pid) == 168, off_writer_pid);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, pose_state) == 172, off_pose_state);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, heartbeat_ns) == 176, off_heartbeat_ns);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, liveness_max_age_ms) == 184, off_liveness_max_age_ms);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_header, writer_version) == 188, off_writer_version);
TRAVD_SHM_STATIC_ASSERT(sizeof(travd_shm_header) == TRAVD_SHM_HEADER_SIZE, header_size);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_cell, state) == 0, off_cell_state);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_cell, p_non_traversable) == 1, off_cell_probability);
TRAVD_SHM_STATIC_ASSERT(offsetof(travd_shm_cell, height_mm) == 2, off_cell_height);
TRAVD_SHM_STATIC_ASSERT(sizeof(travd_shm_cell) == TRAVD_SHM_CELL_SIZE, cell_size);

/* The payload moves as 32-bit words so that every access is atomic (no data
 * race in the C11/C++11 memory model) and may alias the header's and cells'
 * types (GCC/Clang extension, like the __atomic builtins). */
typedef uint32_t __attribute__((may_alias)) travd_shm_word;

/* Bytes needed for a copy of a window of the given size. */
static inline size_t travd_shm_total_size(uint32_t width_cells, uint32_t height_cells) {
  return (size_t)TRAVD_SHM_HEADER_SIZE + (size_t)TRAVD_SHM_CELL_SIZE * (size_t)width_cells * (size_t)height_cells;
}

/* One attempt at a consistent copy of the whole segment (header and cells)
 * into dst, which must be 8-byte aligned (malloc or a uint64_t array is) and
 * hold at least the header's total_size bytes. base is the start of the
 * reader's mapping of the whole segment (mmap of its fstat size). Pass
 * dst_size no larger than that mapping: it also bounds how much of base is
 * read, so a corrupt header cannot make the copy run off the mapping.
 * Returns 0 when dst now holds a consistent snapshot; -1 when the writer was
 * mid-publish (retry; a publish takes well under a millisecond), when the
 * segment is not (yet) a travd map of this layout version, or when dst is too
 * small. Never blocks and never writes to the segment. */
static inline int travd_shm_read(const void* base, void* dst, size_t dst_size) {
  const travd_shm_header* live = (const travd_shm_header*)base;
  const travd_shm_word* src = (const travd_shm_word*)base;
  travd_shm_word* out = (travd_shm_word*)dst;
  const travd_shm_header* copy = (const travd_shm_header*)dst;
  uint32_t s1, s2, width, height;
  size_t total, words, i;

  if (base == NULL || dst == NULL || dst_size < TRAVD_SHM_HEADER_SIZE) return -1;
  s1 = __atomic_load_n(&live->sequence, __ATOMIC_ACQUIRE);
  if ((s1 & 1u) != 0u) return -1;
  /* Constant after creation, but read atomically: a segment caught while
   * being initialised is zero-filled and fails the magic check. */
  if (__atomic_load_n(&live->magic, __ATOMIC_RELAXED) != TRAVD_SHM_MAGIC) return -1;
  width = __atomic_load_n(&live->width_cells, __ATOMIC_RELAXED);
  height = __atomic_load_n(&live->height_cells, __ATOMIC_RELAXED);
  if (width > TRAVD_SHM_MAX_SIDE_CELLS || height > TRAVD_SHM_MAX_SIDE_CELLS) return -1;
  total = travd_shm_total_size(width, height);
  if (total > dst_size) return -1;
  words = total / 4u;
  for (i = 0; i < words; ++i) out[i] = __atomic_load_n(&src[i], __ATOMIC_RELAXED);
  __atomic_thread_fence(__ATOMIC_ACQUIRE);
  s2 = __atomic_load_n(&live->sequence, __ATOMIC_RELAXED);
  if (s1 != s2) return -1;
  if (copy->magic != TRAVD_SHM_MAGIC || copy->layout_version != TRAVD_SHM_LAYOUT_VERSION ||
      copy->header_size != TRAVD_SHM_HEADER_SIZE || copy->cell_size != TRAVD_SHM_CELL_SIZE ||
      copy->width_cells != width || copy->height_cells != height || copy->total_size != total) {
    return -1;
  }
  return 0;
}

/* Cells of a copy made by travd_shm_read (not of the live segment, which may
 * change under the caller). */
static inline const travd_shm_cell* travd_shm_cells(const void* copy) {
  return (const travd_shm_cell*)((const unsigned char*)copy + TRAVD_SHM_HEADER_SIZE);
}

/* Cell (column, row) of a copy; row 0 is the lowest y. No bounds check. */
static inline travd_shm_cell travd_shm_cell_at(const void* copy, uint32_t column, uint32_t row) {
  const travd_shm_header* header = (const travd_shm_header*)copy;
  return travd_shm_cells(copy)[(size_t)row * header->width_cells + column];
}

/* travd_shm_liveness() verdicts. */
#define TRAVD_SHM_LIVE 0            /* heartbeat within the stated maximum age */
#define TRAVD_SHM_NOT_LIVE_STOPPED 1 /* WRITER_STOPPED: the writer shut down */
#define TRAVD_SHM_NOT_LIVE_STALE 2   /* heartbeat (or publish time) older than the maximum age */

/* The maximum age of heartbeat_ns the writer of a copy states, in ns. */
static inline uint64_t travd_shm_max_age_ns(const void* copy) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  const uint32_t ms = h->liveness_max_age_ms != 0u ? h->liveness_max_age_ms : TRAVD_SHM_LIVENESS_MAX_AGE_MS;
  return (uint64_t)ms * 1000000u;
}

/* Age of the writer's last sign of life in a copy, ns, at now_ns
 * (CLOCK_MONOTONIC); 0 when that sign is newer than now_ns. */
static inline uint64_t travd_shm_heartbeat_age_ns(const void* copy, uint64_t now_ns) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  const uint64_t beat = h->heartbeat_ns != 0u ? h->heartbeat_ns : h->publish_time_ns;
  return now_ns > beat ? now_ns - beat : 0u;
}

/* The liveness rule applied to a copy made by travd_shm_read at now_ns
 * (CLOCK_MONOTONIC). The writer_pid hint is the caller's (kill(pid, 0)),
 * since it needs <signal.h>; travd-shm-read shows how. */
static inline int travd_shm_liveness(const void* copy, uint64_t now_ns) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  if ((h->degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u) return TRAVD_SHM_NOT_LIVE_STOPPED;
  if (travd_shm_heartbeat_age_ns(copy, now_ns) > travd_shm_max_age_ns(copy)) return TRAVD_SHM_NOT_LIVE_STALE;
  return TRAVD_SHM_LIVE;
}

#ifdef __cplusplus
}
#endif

#endif /* TRAVD_TRAVD_SHM_H */
