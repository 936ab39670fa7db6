/* libFuzzer target: the case-file reader (INI through libinih, typed keys, sections,
 * materials, patches, probes). The input is written as a case file next to a small valid
 * mesh `m.obj` and material `steel.ini`, then loaded with case_load, and its coupled-run
 * sections ([run], [heat], [vehicle], ...) checked by run_case_check_params. The scratch
 * directory is private (mkdtemp) and removed at exit. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "case/case.h"
#include "fuzz_util.h"
#include "run/run.h"

static const char *dir;

static void setup(void) {
  hb_error err;
  mesh *m = NULL;
  dir = fuzz_scratch();
  if (mesh_block(2, 2, 2, 1, 1, 1, &m, &err) < 0) abort();
  char path[512];
  snprintf(path, sizeof path, "%s/m.obj", dir);
  if (mesh_write_obj(m, path, &err) < 0) abort();
  mesh_destroy(&m);
  snprintf(path, sizeof path, "%s/steel.ini", dir);
  FILE *f = fopen(path, "w");
  if (!f) abort();
  fputs("[material]\nk_w_mk = 40\nrho_kg_m3 = 7800\ncp_j_kgk = 460\nemissivity = 0.5\n", f);
  fclose(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!dir) setup();
  char path[512];
  snprintf(path, sizeof path, "%s/case.ini", dir);
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  fwrite(data, 1, size, f);
  fclose(f);
  hb_error err;
  case_def *cd = NULL;
  const char *sets[1] = {"solver.max_iter=3"};
  if (case_load(path, size % 2, sets, &cd, &err) == HB_OK) case_destroy(&cd);
  (void)run_case_check_params(path, 0, NULL, &err);
  return 0;
}
