/* Shared by the libFuzzer targets: a private scratch directory per process (mkdtemp),
 * removed at exit, and the input written there as a file for a path-taking reader. */
#ifndef HOTBOX_FUZZ_UTIL_H
#define HOTBOX_FUZZ_UTIL_H
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char fuzz_dir[64];

static void fuzz_cleanup(void) {
  if (!fuzz_dir[0]) return;
  char cmd[128];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", fuzz_dir);
  if (system(cmd) != 0) fprintf(stderr, "fuzz: could not remove %s\n", fuzz_dir);
}

/* The scratch directory, made on the first call (aborts if it cannot be). */
static const char *fuzz_scratch(void) {
  if (fuzz_dir[0]) return fuzz_dir;
  snprintf(fuzz_dir, sizeof fuzz_dir, "/tmp/hotbox_fuzz.XXXXXX");
  if (!mkdtemp(fuzz_dir)) abort();
  atexit(fuzz_cleanup);
  return fuzz_dir;
}

/* Writes data to scratch/name and returns the path in path[n]; 0 on failure. */
static int fuzz_write(const char *name, const uint8_t *data, size_t size, char *path, size_t n) {
  snprintf(path, n, "%s/%s", fuzz_scratch(), name);
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  int ok = fwrite(data, 1, size, f) == size;
  return fclose(f) == 0 && ok;
}
#endif
