/*
 * daemon_shm_probe: the motion controller of the whole-daemon tests. A
 * separate process, in C99, that knows nothing of travd but
 * include/travd/travd_shm.h, reads the live map while the daemon publishes.
 *
 *   daemon_shm_probe NAME OUT_DIR MAX_SECONDS MAX_DUMPS
 *
 * Waits for the segment NAME to appear, then takes a consistent copy with
 * travd_shm_read() about once a millisecond until the writer marks
 * TRAVD_SHM_DEGRADED_WRITER_STOPPED, SIGTERM arrives or MAX_SECONDS pass.
 * Every accepted copy is checked for signs of a torn read that the seqlock
 * should have made impossible:
 *   - the header's per-state counts must equal the states of the cells;
 *   - an accepted copy with the same map_sequence as the previous one must
 *     have identical content (header fields but heartbeat_ns, and cells);
 *   - map_sequence and publish_time_ns never go backwards;
 *   - unobserved cells carry the prior and "no height", states are 0..3.
 * The first MAX_DUMPS distinct map_sequence values are written as raw copies
 * OUT_DIR/shm-<map_sequence>.bin (the test compares them with the UDP maps);
 * OUT_DIR/report.txt gets "key value" lines. After the writer stopped, the
 * mapping that is still held is read once more: the final seqlock word, the
 * degraded bits and the map_sequence go into the report.
 * Exit status: 0 report written, 1 no segment or no consistent copy, 2 usage.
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

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int signal_number) {
  (void)signal_number;
  g_stop = 1;
}

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static void sleep_us(long us) {
  struct timespec pause;
  pause.tv_sec = us / 1000000L;
  pause.tv_nsec = (us % 1000000L) * 1000L;
  nanosleep(&pause, NULL);
}

/* FNV-1a over the content of a copy, leaving out the seqlock word and the
 * degraded bits (the writer may set WRITER_STOPPED on an unchanged map) and
 * heartbeat_ns (it advances on an unchanged map: the liveness rule). */
static uint64_t content_hash(const unsigned char* copy, size_t total) {
  const size_t beat = offsetof(travd_shm_header, heartbeat_ns);
  uint64_t hash = 1469598103934665603ull;
  size_t i;
  for (i = 0; i < total; ++i) {
    if (i >= 24 && i < 32) continue;
    if (i >= beat && i < beat + sizeof(uint64_t)) continue;
    hash ^= copy[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

typedef struct stats {
  unsigned long attempts_before_first, accepted, retries, torn_counts, torn_repeat, bad_cells, nonmonotonic,
      distinct, dumped, write_errors;
  uint64_t first_map_sequence, last_map_sequence, last_publish_ns;
  uint32_t max_traversable, max_non_traversable, max_unknown, width, height, writer_pid;
  int saw_writer_stopped, have_final;
  uint32_t final_sequence_word, final_degraded_bits;
  uint64_t final_map_sequence;
  double wait_for_segment_s, read_seconds;
} stats;

/* Checks one accepted copy (see the list at the top) and dumps it when its
 * map_sequence is new. */
static void check_copy(const unsigned char* copy, stats* s, uint64_t* last_hash, int* have_last,
                       const char* out_dir, unsigned long max_dumps) {
  const travd_shm_header* h = (const travd_shm_header*)(const void*)copy;
  const travd_shm_cell* cells = travd_shm_cells(copy);
  size_t n = (size_t)h->width_cells * (size_t)h->height_cells, i;
  uint32_t counts[4] = {0, 0, 0, 0};
  int bad = 0;
  uint64_t hash;
  for (i = 0; i < n; ++i) {
    const travd_shm_cell c = cells[i];
    if (c.state > 3u) {
      bad = 1;
      continue;
    }
    counts[c.state]++;
    if (c.state == TRAVD_SHM_STATE_UNOBSERVED &&
        (c.p_non_traversable != TRAVD_SHM_PROBABILITY_PRIOR || c.height_mm != TRAVD_SHM_HEIGHT_NONE)) {
      bad = 1;
    }
  }
  if (bad) s->bad_cells++;
  if (counts[0] != h->count_unobserved || counts[1] != h->count_unknown || counts[2] != h->count_traversable ||
      counts[3] != h->count_non_traversable) {
    s->torn_counts++;
  }
  hash = content_hash(copy, (size_t)h->total_size);
  if (*have_last && h->map_sequence == s->last_map_sequence && hash != *last_hash) s->torn_repeat++;
  if (*have_last && (h->map_sequence < s->last_map_sequence || h->publish_time_ns < s->last_publish_ns)) {
    s->nonmonotonic++;
  }
  if (!*have_last || h->map_sequence != s->last_map_sequence) {
    if (h->map_sequence > 0) {
      s->distinct++;
      if (s->first_map_sequence == 0) s->first_map_sequence = h->map_sequence;
      if (s->dumped < max_dumps) {
        char path[4096];
        FILE* f;
        snprintf(path, sizeof path, "%s/shm-%llu.bin", out_dir, (unsigned long long)h->map_sequence);
        f = fopen(path, "wb");
        if (f == NULL || fwrite(copy, 1, (size_t)h->total_size, f) != (size_t)h->total_size) s->write_errors++;
        if (f != NULL && fclose(f) != 0) s->write_errors++;
        s->dumped++;
      }
    }
  }
  if (h->count_traversable > s->max_traversable) s->max_traversable = h->count_traversable;
  if (h->count_non_traversable > s->max_non_traversable) s->max_non_traversable = h->count_non_traversable;
  if (h->count_unknown > s->max_unknown) s->max_unknown = h->count_unknown;
  s->last_map_sequence = h->map_sequence;
  s->last_publish_ns = h->publish_time_ns;
  s->width = h->width_cells;
  s->height = h->height_cells;
  s->writer_pid = h->writer_pid;
  *last_hash = hash;
  *have_last = 1;
}

static int write_report(const char* out_dir, const stats* s) {
  char path[4096];
  FILE* f;
  snprintf(path, sizeof path, "%s/report.txt", out_dir);
  f = fopen(path, "w");
  if (f == NULL) return -1;
  fprintf(f, "attempts_before_first %lu\naccepted %lu\nretries %lu\ntorn_counts %lu\ntorn_repeat %lu\n",
          s->attempts_before_first, s->accepted, s->retries, s->torn_counts, s->torn_repeat);
  fprintf(f, "bad_cells %lu\nnonmonotonic %lu\ndistinct %lu\ndumped %lu\nwrite_errors %lu\n", s->bad_cells,
          s->nonmonotonic, s->distinct, s->dumped, s->write_errors);
  fprintf(f, "first_map_sequence %llu\nlast_map_sequence %llu\n", (unsigned long long)s->first_map_sequence,
          (unsigned long long)s->last_map_sequence);
  fprintf(f, "max_traversable %u\nmax_non_traversable %u\nmax_unknown %u\nwidth %u\nheight %u\nwriter_pid %u\n",
          s->max_traversable, s->max_non_traversable, s->max_unknown, s->width, s->height, s->writer_pid);
  fprintf(f, "saw_writer_stopped %d\nhave_final %d\nfinal_sequence_word %u\nfinal_degraded_bits %u\n",
          s->saw_writer_stopped, s->have_final, s->final_sequence_word, s->final_degraded_bits);
  fprintf(f, "final_map_sequence %llu\nwait_for_segment_s %.4f\nread_seconds %.4f\n",
          (unsigned long long)s->final_map_sequence, s->wait_for_segment_s, s->read_seconds);
  return fclose(f) == 0 ? 0 : -1;
}

int main(int argc, char** argv) {
  const char* name;
  const char* out_dir;
  double max_seconds, start, deadline, read_start;
  unsigned long max_dumps;
  struct sigaction action;
  struct stat info;
  const void* base = NULL;
  size_t size = 0;
  unsigned char* copy;
  stats s;
  uint64_t last_hash = 0;
  int have_last = 0, fd = -1;

  if (argc != 5) {
    fprintf(stderr, "usage: daemon_shm_probe NAME OUT_DIR MAX_SECONDS MAX_DUMPS\n");
    return 2;
  }
  name = argv[1];
  out_dir = argv[2];
  max_seconds = atof(argv[3]);
  max_dumps = strtoul(argv[4], NULL, 10);
  memset(&s, 0, sizeof s);
  memset(&action, 0, sizeof action);
  action.sa_handler = on_signal;
  sigaction(SIGTERM, &action, NULL);
  sigaction(SIGINT, &action, NULL);

  start = now_s();
  deadline = start + max_seconds;
  /* The daemon creates the segment at start-up; wait for it. */
  while (!g_stop && now_s() < deadline) {
    fd = shm_open(name, O_RDONLY, 0);
    if (fd >= 0) {
      if (fstat(fd, &info) == 0 && (size_t)info.st_size >= TRAVD_SHM_HEADER_SIZE) break;
      close(fd);
      fd = -1;
    }
    sleep_us(2000);
  }
  if (fd < 0) {
    fprintf(stderr, "daemon_shm_probe: %s: no segment within %.1f s\n", name, max_seconds);
    return 1;
  }
  size = (size_t)info.st_size;
  base = mmap(NULL, size, PROT_READ, MAP_SHARED, fd, 0);
  close(fd);
  if (base == MAP_FAILED) {
    fprintf(stderr, "daemon_shm_probe: %s: mmap: %s\n", name, strerror(errno));
    return 1;
  }
  s.wait_for_segment_s = now_s() - start;
  copy = (unsigned char*)malloc(size);
  if (copy == NULL) return 1;

  read_start = now_s();
  while (!g_stop && now_s() < deadline) {
    if (travd_shm_read(base, copy, size) == 0) {
      const travd_shm_header* h = (const travd_shm_header*)(const void*)copy;
      s.accepted++;
      check_copy(copy, &s, &last_hash, &have_last, out_dir, max_dumps);
      if ((h->degraded_bits & TRAVD_SHM_DEGRADED_WRITER_STOPPED) != 0u) {
        s.saw_writer_stopped = 1;
        break;
      }
    } else if (s.accepted == 0) {
      s.attempts_before_first++;
    } else {
      s.retries++;
    }
    sleep_us(1000);
  }
  s.read_seconds = now_s() - read_start;
  if (s.saw_writer_stopped) {
    /* The daemon has unlinked the name by now (or is about to); the mapping
     * held here must still show the final map, stable. */
    const travd_shm_header* live = (const travd_shm_header*)base;
    int attempt;
    sleep_us(200000);
    for (attempt = 0; attempt < 100; ++attempt) {
      if (travd_shm_read(base, copy, size) == 0) {
        const travd_shm_header* h = (const travd_shm_header*)(const void*)copy;
        s.have_final = 1;
        s.final_map_sequence = h->map_sequence;
        break;
      }
      sleep_us(1000);
    }
    s.final_sequence_word = __atomic_load_n(&live->sequence, __ATOMIC_ACQUIRE);
    s.final_degraded_bits = __atomic_load_n(&live->degraded_bits, __ATOMIC_ACQUIRE);
  }
  munmap((void*)base, size);
  free(copy);
  if (write_report(out_dir, &s) != 0) {
    fprintf(stderr, "daemon_shm_probe: cannot write %s/report.txt\n", out_dir);
    return 1;
  }
  return s.accepted > 0 ? 0 : 1;
}
