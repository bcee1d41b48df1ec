/*
 * travd-shm-read: inspects the map travd publishes in shared memory, using
 * only the public C header (it doubles as the example a controller author
 * copies: open read-only, map the fstat size, travd_shm_read into a private
 * buffer, retry on -1).
 *
 *   travd-shm-read NAME [--once | --watch] [--ascii] [--interval-ms N]
 *   travd-shm-read --help | --version
 *
 * --once (default) prints the header, per-state cell counts and, with
 * --ascii, a coarse rendering (top line = highest y; '#' non-traversable,
 * '?' unknown, '.' traversable, ' ' unobserved, 'R' robot; each character
 * shows the most cautious state of the cells it covers). --watch prints one
 * line per interval until interrupted.
 *
 * Liveness (the rule of travd_shm.h, which a controller should copy): every
 * line says "live", "STALE" (heartbeat older than the writer's stated maximum
 * age: the daemon died, hangs or is stopped), "STOPPED" (WRITER_STOPPED) or
 * "GONE" (kill(writer_pid, 0) says no such process: a hint that is quicker
 * than the age). --watch also checks, every interval, whether the name now
 * refers to another segment (st_dev/st_ino of a fresh shm_open) and then
 * reattaches to it and says so ("reattached: ..."): a restarted daemon's map
 * is followed without restarting the reader. Exit status: 0 ok (--once: the
 * map is live), 1 segment missing/unreadable, no consistent copy, or (--once)
 * a map that is not live, 2 usage.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "travd/travd_shm.h"
#include "travd_version.h"

typedef struct segment {
  const void* base;
  size_t size;
  void* copy;
  dev_t device; /* identity of the segment mapped, to notice a new one under the name */
  ino_t inode;
} segment;

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int signal_number) {
  (void)signal_number;
  g_stop = 1;
}

static void sleep_ms(long ms) {
  struct timespec pause;
  pause.tv_sec = ms / 1000;
  pause.tv_nsec = (ms % 1000) * 1000000L;
  nanosleep(&pause, NULL);
}

static uint64_t monotonic_now_ns(void) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return (uint64_t)now.tv_sec * 1000000000u + (uint64_t)now.tv_nsec;
}

static double age_ms(uint64_t time_ns) {
  const uint64_t now_ns = monotonic_now_ns();
  return now_ns >= time_ns ? (double)(now_ns - time_ns) / 1e6 : -(double)(time_ns - now_ns) / 1e6;
}

/* 0 on success; prints the reason and returns -1 otherwise. */
static int open_segment(const char* name, segment* out, int quiet) {
  struct stat info;
  void* base;
  int fd = shm_open(name, O_RDONLY, 0);
  if (fd < 0) {
    if (!quiet) fprintf(stderr, "travd-shm-read: %s: shm_open: %s\n", name, strerror(errno));
    return -1;
  }
  if (fstat(fd, &info) != 0) {
    if (!quiet) fprintf(stderr, "travd-shm-read: %s: fstat: %s\n", name, strerror(errno));
    close(fd);
    return -1;
  }
  if ((size_t)info.st_size < TRAVD_SHM_HEADER_SIZE) {
    if (!quiet) fprintf(stderr, "travd-shm-read: %s: not a travd map (size %ld)\n", name, (long)info.st_size);
    close(fd);
    return -1;
  }
  base = mmap(NULL, (size_t)info.st_size, PROT_READ, MAP_SHARED, fd, 0);
  close(fd);
  if (base == MAP_FAILED) {
    if (!quiet) fprintf(stderr, "travd-shm-read: %s: mmap: %s\n", name, strerror(errno));
    return -1;
  }
  out->base = base;
  out->size = (size_t)info.st_size;
  out->device = info.st_dev;
  out->inode = info.st_ino;
  out->copy = malloc(out->size); /* malloc is suitably aligned for the header */
  if (out->copy == NULL) {
    munmap(base, out->size);
    if (!quiet) fprintf(stderr, "travd-shm-read: %s: out of memory\n", name);
    return -1;
  }
  return 0;
}

static void close_segment(segment* seg) {
  munmap((void*)seg->base, seg->size);
  free(seg->copy);
  seg->base = NULL;
  seg->copy = NULL;
}

/* 1 when name now refers to a segment other than the one mapped (a
 * restarted daemon unlinked ours and created its own), else 0. */
static int replaced(const char* name, const segment* seg) {
  struct stat info;
  int fd = shm_open(name, O_RDONLY, 0), other = 0;
  if (fd < 0) return 0; /* unlinked (a clean stop) and nothing new yet: keep ours */
  if (fstat(fd, &info) == 0) other = info.st_dev != seg->device || info.st_ino != seg->inode;
  close(fd);
  return other;
}

/* The liveness rule of travd_shm.h plus the writer_pid hint; fills why. */
static int liveness(const void* copy, char* why, size_t why_size) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  const uint64_t now_ns = monotonic_now_ns();
  const int verdict = travd_shm_liveness(copy, now_ns);
  const double beat_ms = (double)travd_shm_heartbeat_age_ns(copy, now_ns) / 1e6;
  const double max_ms = (double)travd_shm_max_age_ns(copy) / 1e6;
  if (verdict == TRAVD_SHM_NOT_LIVE_STOPPED) {
    snprintf(why, why_size, "STOPPED (writer %u shut down)", h->writer_pid);
    return verdict;
  }
  if (h->writer_pid != 0u && kill((pid_t)h->writer_pid, 0) != 0 && errno == ESRCH) {
    snprintf(why, why_size, "GONE (writer %u does not exist; heartbeat %.0f ms old)", h->writer_pid, beat_ms);
    return TRAVD_SHM_NOT_LIVE_STALE;
  }
  if (verdict == TRAVD_SHM_NOT_LIVE_STALE) {
    snprintf(why, why_size, "STALE (heartbeat %.0f ms old > %.0f ms)", beat_ms, max_ms);
  } else {
    snprintf(why, why_size, "live (heartbeat %.0f ms old)", beat_ms);
  }
  return verdict;
}

/* A publish takes well under a millisecond; 200 tries 50 us apart is ample. */
static int snapshot(const segment* seg) {
  int attempt;
  for (attempt = 0; attempt < 200; ++attempt) {
    struct timespec pause = {0, 50000L};
    if (travd_shm_read(seg->base, seg->copy, seg->size) == 0) return 0;
    nanosleep(&pause, NULL);
  }
  return -1;
}

static void count_states(const void* copy, uint32_t counts[4]) {
  const travd_shm_header* header = (const travd_shm_header*)copy;
  const travd_shm_cell* cells = travd_shm_cells(copy);
  size_t n = (size_t)header->width_cells * header->height_cells, i;
  counts[0] = counts[1] = counts[2] = counts[3] = 0;
  for (i = 0; i < n; ++i) {
    if (cells[i].state < 4) ++counts[cells[i].state];
  }
}

static void print_header(const void* copy) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  uint32_t counts[4];
  count_states(copy, counts);
  printf("layout_version   %u (header %u B, cell %u B, total %llu B)\n", h->layout_version, h->header_size,
         h->cell_size, (unsigned long long)h->total_size);
  printf("map_sequence     %llu\n", (unsigned long long)h->map_sequence);
  printf("degraded_bits    0x%08x%s\n", h->degraded_bits,
         (h->degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) ? " (writer stopped)" : "");
  printf("window           %u x %u cells of %.3f m, origin (%.3f, %.3f) m = cell (%d, %d)\n", h->width_cells,
         h->height_cells, h->cell_m, h->origin_x_m, h->origin_y_m, h->origin_ix, h->origin_iy);
  printf("robot            (%.3f, %.3f, %.3f) m, q xyzw (%.4f, %.4f, %.4f, %.4f)\n", h->robot_x_m, h->robot_y_m,
         h->robot_z_m, h->robot_qx, h->robot_qy, h->robot_qz, h->robot_qw);
  printf("capture_time_ns  %llu (age %.1f ms)\n", (unsigned long long)h->capture_time_ns, age_ms(h->capture_time_ns));
  printf("publish_time_ns  %llu (age %.1f ms)\n", (unsigned long long)h->publish_time_ns, age_ms(h->publish_time_ns));
  printf("writer_pid       %u\n", h->writer_pid);
  if (h->writer_version == 0u) {
    printf("writer_version   not reported (older writer)\n");
  } else {
    printf("writer_version   %u.%u.%u\n", h->writer_version >> 16, (h->writer_version >> 8) & 0xffu,
           h->writer_version & 0xffu);
  }
  printf("pose_state       0x%08x (source %s, %s, reason %s, weak axes 0x%02x)\n", h->pose_state,
         travd_pose_source_name(TRAVD_POSE_STATE_SOURCE(h->pose_state)),
         travd_pose_status_name(TRAVD_POSE_STATE_STATUS(h->pose_state)),
         travd_pose_reason_name(TRAVD_POSE_STATE_REASON(h->pose_state)), TRAVD_POSE_STATE_WEAK_AXES(h->pose_state));
  printf("heartbeat_ns     %llu (age %.1f ms, max %u ms)\n", (unsigned long long)h->heartbeat_ns,
         age_ms(h->heartbeat_ns), h->liveness_max_age_ms);
  printf("cells            unobserved %u, unknown %u, traversable %u, non-traversable %u%s\n", counts[0], counts[1],
         counts[2], counts[3],
         (counts[0] == h->count_unobserved && counts[1] == h->count_unknown && counts[2] == h->count_traversable &&
          counts[3] == h->count_non_traversable)
             ? ""
             : " (header counts DISAGREE)");
}

/* Most cautious first: non-traversable, unknown, traversable, unobserved. */
static int caution(uint8_t state) {
  static const int rank[4] = {0, 2, 1, 3};
  return state < 4 ? rank[state] : 3;
}

static void print_ascii(const void* copy) {
  const travd_shm_header* h = (const travd_shm_header*)copy;
  static const char glyph[4] = {' ', '?', '.', '#'};
  const uint32_t max_columns = 80, max_rows = 40;
  uint32_t step = 1, columns, rows, r, c;
  long robot_column, robot_row;
  while ((h->width_cells + step - 1) / step > max_columns || (h->height_cells + step - 1) / step > max_rows) ++step;
  columns = (h->width_cells + step - 1) / step;
  rows = (h->height_cells + step - 1) / step;
  robot_column = (long)((h->robot_x_m - h->origin_x_m) / (h->cell_m * step));
  robot_row = (long)((h->robot_y_m - h->origin_y_m) / (h->cell_m * step));
  printf("+");
  for (c = 0; c < columns; ++c) putchar('-');
  printf("+  (1 char = %u x %u cells)\n", step, step);
  for (r = rows; r-- > 0;) {
    putchar('|');
    for (c = 0; c < columns; ++c) {
      uint8_t worst = TRAVD_SHM_STATE_UNOBSERVED;
      uint32_t y, x;
      for (y = r * step; y < (r + 1) * step && y < h->height_cells; ++y) {
        for (x = c * step; x < (c + 1) * step && x < h->width_cells; ++x) {
          uint8_t s = travd_shm_cell_at(copy, x, y).state;
          if (caution(s) > caution(worst)) worst = s;
        }
      }
      putchar((long)c == robot_column && (long)r == robot_row ? 'R' : glyph[worst < 4 ? worst : 0]);
    }
    printf("|\n");
  }
  printf("+");
  for (c = 0; c < columns; ++c) putchar('-');
  printf("+\n");
}

static const char usage_line[] = "Usage: travd-shm-read NAME [--once | --watch] [--ascii] [--interval-ms N]\n";

static int usage(void) {
  fputs(usage_line, stderr);
  fputs("Run with --help for more information.\n", stderr);
  return 2;
}

/* What --help prints (and the man page is made of: packaging/man_page.sh). */
static int help(void) {
  fputs("travd-shm-read: inspect the map travd publishes in POSIX shared memory\n", stdout);
  fputs(usage_line, stdout);
  fputs("\n"
        "NAME is the segment's name, travd's shm.name (e.g. /travd_map).\n"
        "\n"
        "Options:\n"
        "  --once            print the header and per-state cell counts once (default)\n"
        "  --watch           print one line per interval until interrupted; follow a\n"
        "                    restarted daemon's new segment (\"reattached: ...\")\n"
        "  --ascii           with --once: a coarse rendering, top line = highest y:\n"
        "                    '#' non-traversable, '?' unknown, '.' traversable,\n"
        "                    ' ' unobserved, 'R' robot\n"
        "  --interval-ms N   --watch interval, 1..60000 ms (default 500)\n"
        "  --version         print the version and exit\n"
        "  -h, --help        print this help and exit\n"
        "\n"
        "Each line says live, STALE (heartbeat older than the writer's stated maximum\n"
        "age), STOPPED (the writer stopped cleanly) or GONE (the writer process is gone).\n"
        "\n"
        "Exit status: 0 ok (--once: the map is live); 1 segment missing or unreadable,\n"
        "no consistent copy, or (--once) a map that is not live; 2 usage.\n",
        stdout);
  return 0;
}

int main(int argc, char** argv) {
  const char* name = NULL;
  int watch = 0, ascii = 0, i;
  long interval_ms = 500;
  segment seg;
  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) return help();
    if (strcmp(argv[i], "--version") == 0) {
      printf("travd-shm-read %s\n", TRAVD_VERSION_FULL);
      return 0;
    }
    if (strcmp(argv[i], "--once") == 0) {
      watch = 0;
    } else if (strcmp(argv[i], "--watch") == 0) {
      watch = 1;
    } else if (strcmp(argv[i], "--ascii") == 0) {
      ascii = 1;
    } else if (strcmp(argv[i], "--interval-ms") == 0 && i + 1 < argc) {
      char* end = NULL;
      interval_ms = strtol(argv[++i], &end, 10);
      if (end == argv[i] || *end != '\0' || interval_ms < 1 || interval_ms > 60000) return usage();
    } else if (argv[i][0] != '-' && name == NULL) {
      name = argv[i];
    } else {
      return usage();
    }
  }
  if (name == NULL) return usage();
  if (open_segment(name, &seg, 0) != 0) return 1;

  if (!watch) {
    int status = 0;
    if (snapshot(&seg) != 0) {
      fprintf(stderr, "travd-shm-read: %s: no consistent copy (not a travd map of layout %u, or writer stuck)\n",
              name, TRAVD_SHM_LAYOUT_VERSION);
      status = 1;
    } else {
      char why[160];
      print_header(seg.copy);
      if (liveness(seg.copy, why, sizeof why) != TRAVD_SHM_LIVE) status = 1;
      printf("liveness         %s\n", why);
      if (ascii) print_ascii(seg.copy);
    }
    close_segment(&seg);
    return status;
  }

  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  while (!g_stop) {
    /* A restarted daemon is a new segment under the same name: follow it. A
     * stopped or dead one's segment stays mapped (and flagged) until then. */
    if (seg.base != NULL && replaced(name, &seg)) {
      close_segment(&seg);
      if (open_segment(name, &seg, 1) == 0) {
        printf("%s: reattached: new segment (inode %llu)\n", name, (unsigned long long)seg.inode);
      }
    }
    if (seg.base == NULL && open_segment(name, &seg, 1) != 0) {
      printf("%s: waiting for the segment\n", name);
    } else if (snapshot(&seg) != 0) {
      printf("%s: no consistent copy\n", name);
    } else {
      const travd_shm_header* h = (const travd_shm_header*)seg.copy;
      uint32_t counts[4];
      char why[160];
      count_states(seg.copy, counts);
      (void)liveness(seg.copy, why, sizeof why);
      printf("seq %llu  age %.1f ms  degraded 0x%08x  robot (%.2f, %.2f)  free %u  blocked %u  unknown %u  "
             "unobserved %u  writer %u  %s\n",
             (unsigned long long)h->map_sequence, age_ms(h->capture_time_ns), h->degraded_bits, h->robot_x_m,
             h->robot_y_m, counts[TRAVD_SHM_STATE_TRAVERSABLE], counts[TRAVD_SHM_STATE_NON_TRAVERSABLE],
             counts[TRAVD_SHM_STATE_UNKNOWN], counts[TRAVD_SHM_STATE_UNOBSERVED], h->writer_pid, why);
      if (ascii) print_ascii(seg.copy);
    }
    fflush(stdout);
    sleep_ms(interval_ms);
  }
  if (seg.base != NULL) close_segment(&seg);
  return 0;
}
