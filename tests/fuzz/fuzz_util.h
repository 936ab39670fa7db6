/* Shared by the libFuzzer targets: a private scratch directory per process (mkdtemp),
 * removed at exit, and the input written there as a file for a path-taking reader. */
#ifndef HOTBOX_FUZZ_UTIL_H
#define HOTBOX_FUZZ_UTIL_H
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/core.h"

static char fuzz_dir[64];

static inline void fuzz_cleanup(void) {
  if (!fuzz_dir[0]) return;
  char cmd[128];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", fuzz_dir);
  if (system(cmd) != 0) fprintf(stderr, "fuzz: could not remove %s\n", fuzz_dir);
}

/* The scratch directory, made on the first call (aborts if it cannot be). */
static inline const char *fuzz_scratch(void) {
  if (fuzz_dir[0]) return fuzz_dir;
  snprintf(fuzz_dir, sizeof fuzz_dir, "/tmp/hotbox_fuzz.XXXXXX");
  if (!mkdtemp(fuzz_dir)) abort();
  atexit(fuzz_cleanup);
  return fuzz_dir;
}

/* Writes data to scratch/name and returns the path in path[n]; 0 on failure. */
static inline int fuzz_write(const char *name, const uint8_t *data, size_t size, char *path, size_t n) {
  snprintf(path, n, "%s/%s", fuzz_scratch(), name);
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  int ok = fwrite(data, 1, size, f) == size;
  return fclose(f) == 0 && ok;
}
#define FUZZ_SLACK 64 /* bytes an edited image may grow by */

static inline uint32_t fuzz_u32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* An edit of a valid file image base (n bytes) into buf (n + FUZZ_SLACK bytes): data bytes 0-3
 * the new length (modulo n + FUZZ_SLACK; 0xffffffff or a shorter input: n), byte 4 bit 0
 * whether to recompute the trailing FNV-1a (the last 8 bytes, over the summed bytes before
 * them; summed < 0: all of them), then patches of (offset u32, count u8, bytes). Returns the
 * length. So a fuzzer reaches the checks behind a checksum, not only the checksum. */
static inline long fuzz_edit_image(const unsigned char *base, long n, long summed, const uint8_t *data,
                            size_t size, unsigned char *buf) {
  uint32_t L = size >= 4 ? fuzz_u32(data) : 0xffffffffu;
  long len = L == 0xffffffffu ? n : (long)(L % (uint32_t)(n + FUZZ_SLACK));
  memset(buf, 0, (size_t)n + FUZZ_SLACK);
  memcpy(buf, base, (size_t)n);
  for (size_t i = 5; i + 5 <= size;) {
    uint32_t off = fuzz_u32(data + i) % (uint32_t)(n + FUZZ_SLACK);
    size_t cnt = data[i + 4];
    i += 5;
    for (size_t k = 0; k < cnt && i < size && off + k < (size_t)n + FUZZ_SLACK; k++, i++)
      buf[off + k] = data[i];
  }
  long sum_at = len - 8, from = summed < 0 ? 0 : sum_at - summed;
  if (size > 4 && (data[4] & 1) && sum_at >= 0 && from >= 0) {
    uint64_t h = hb_fnv1a(HB_FNV_OFFSET, buf + from, (size_t)(sum_at - from));
    memcpy(buf + sum_at, &h, sizeof h);
  }
  return len;
}
#endif
