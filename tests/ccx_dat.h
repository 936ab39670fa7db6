/* Reads CalculiX .dat node temperatures (*NODE PRINT NT) and runs ccx jobs: shared by the
 * ccx cross-check tests and the benchmarks. */
#ifndef HOTBOX_CCX_DAT_H
#define HOTBOX_CCX_DAT_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/core.h"

/* Node temperatures from the last "temperatures for set" block of a ccx .dat file;
 * returns the number of nodes read (node ids 1..n). */
static inline hb_int ccx_read_dat(const char *path, double *T, hb_int n) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  char line[512];
  hb_int got = 0;
  int in_block = 0;
  while (fgets(line, sizeof line, f)) {
    if (strstr(line, "temperatures for set")) {
      in_block = 1;
      got = 0;
      for (hb_int i = 0; i < n; i++) T[i] = NAN;
      continue;
    }
    if (!in_block) continue;
    long long id;
    double t;
    if (sscanf(line, "%lld %lf", &id, &t) == 2) {
      if (id >= 1 && id <= n) {
        T[id - 1] = t;
        got++;
      }
    } else if (got > 0 && strspn(line, " \t\r\n") != strlen(line)) {
      in_block = 0; /* another table follows */
    }
  }
  fclose(f);
  return got;
}
/* `ccx -i name` in dir (one thread, log in dir/name.log): ccx's exit status. */
static inline int ccx_run_job(const char *dir, const char *name) {
  char cmd[1400];
  snprintf(cmd, sizeof cmd, "cd '%s' && OMP_NUM_THREADS=1 ccx -i %s > %s.log 2>&1", dir, name,
           name);
  return system(cmd);
}

/* For a cross-check test: 0 and a SKIP line when ccx is not on PATH (the test then exits
 * CCX_SKIP, which ctest reports as skipped: SKIP_RETURN_CODE); else 1 with a fresh
 * work directory made from the mkdtemp template dir (-1 if that fails). */
#define CCX_SKIP 77
static inline int ccx_test_begin(char *dir) {
  if (system("command -v ccx > /dev/null 2>&1") != 0) {
    printf("SKIP: ccx (CalculiX) not found on PATH\n");
    return 0;
  }
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    return -1;
  }
  return 1;
}

/* The test's exit status rc: the work directory is removed when it passed, kept otherwise. */
static inline int ccx_test_end(const char *dir, int rc) {
  if (rc == 0) {
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  } else {
    printf("     keeping %s for inspection\n", dir);
  }
  return rc;
}

#endif
