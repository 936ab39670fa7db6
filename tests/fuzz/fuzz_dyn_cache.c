/* libFuzzer target: the dynamics cache entry reader (dyn_run_cache_load: header, key,
 * summary, checksum, then every field against the run and physical bounds). Blind bytes
 * would almost never pass the checksum, so the input edits a valid entry made at start-up
 * (a 10 m run of the default model): bytes 0-3 the new length (modulo the entry's + 64;
 * 0xffffffff or a shorter input: unchanged),
 * byte 4 bit 0 whether to recompute the summary's checksum after the edits, then patches of
 * (offset u32, count u8, bytes). A hit must be a summary whose counts fit its arrays and
 * whose forces are finite (what the heat module reads); a failure must say why. */
#include <math.h>

#include "dynamics/dynamics.h"
#include "fuzz_util.h"

static dyn_model_params P;
static dyn_run_opts O;
static unsigned char *entry;
static long entry_len;
static char path[256];

static void setup(void) {
  hb_error err;
  dyn_model_params_default(&P);
  O = (dyn_run_opts){.speed_m_s = 300 / 3.6, .distance_m = 10, .run_in_m = 5, .output_hz = 0,
                     .cache_dir = fuzz_scratch()};
  dyn_load_summary *s = calloc(1, sizeof *s);
  if (!s || dyn_run(&P, &O, s, &err) < 0) abort();
  free(s);
  snprintf(path, sizeof path, "%s/dyn_%016llx.bin", O.cache_dir,
           (unsigned long long)dyn_run_hash(&P, &O));
  FILE *f = fopen(path, "rb");
  if (!f || fseek(f, 0, SEEK_END) || (entry_len = ftell(f)) <= 0) abort();
  rewind(f);
  entry = malloc((size_t)entry_len);
  if (!entry || fread(entry, 1, (size_t)entry_len, f) != (size_t)entry_len) abort();
  fclose(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!entry) setup();
  unsigned char *buf = malloc((size_t)entry_len + FUZZ_SLACK);
  dyn_load_summary *s = malloc(sizeof *s);
  if (!buf || !s) abort();
  long len = fuzz_edit_image(entry, entry_len, (long)sizeof(dyn_load_summary), data, size, buf);
  FILE *f = fopen(path, "wb");
  if (!f) abort();
  fwrite(buf, 1, (size_t)len, f);
  fclose(f);
  hb_error err = {0};
  int hit = 0;
  int rc = dyn_run_cache_load(&P, &O, s, &hit, &err);
  if (rc < 0 && !err.msg[0]) abort();
  if (rc == HB_OK && hit) {
    if (s->series_n < 0 || s->series_n > DYN_RUN_SERIES || s->rows < 1 || s->rows > 2) abort();
    for (int k = 0; k < DYN_MODEL_NBOX; k++)
      for (int r = 0; r < s->rows; r++) {
        if (!isfinite(s->row_mean_n[k][r]) || s->row_mean_n[k][r] < 0) abort();
        for (int i = 0; i < s->series_n; i++)
          if (!isfinite(s->series_radial_n[k][r][i])) abort();
      }
  }
  free(buf);
  free(s);
  return 0;
}
