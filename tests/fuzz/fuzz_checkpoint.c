/* libFuzzer target: the transient checkpoint reader (run_checkpoint_read, what --resume
 * reads: size, magic, unknowns, input hashes, time, rows, energies, temperatures, checksum).
 * The input edits a valid checkpoint of 4 unknowns built here in the format run_transient.c
 * writes (magic "HBTRANS2", int64 n, hashes config, profile, mesh, t_s, energies, rows, T, T',
 * FNV-1a of the bytes before): bytes 0-3 the new length (modulo the image's + 64;
 * 0xffffffff or a shorter input: unchanged), byte 4 bit 0 whether to recompute the checksum,
 * then patches of (offset u32, count u8, bytes). An accepted checkpoint must have its time
 * within the profile and every temperature in 0 .. 5000 K; a refusal must say why. */
#include <math.h>

#include "fuzz_util.h"
#include "run/run.h"

#define N 4
static const run_checkpoint_expect E = {N, 1, 2, 3, 3600.0, 60.0, 3};
static unsigned char image[8 + 8 + 3 * 8 + 4 * 8 + 8 + 16 * N + 8];

static unsigned char *put(unsigned char *p, const void *v, size_t n) {
  memcpy(p, v, n);
  return p + n;
}

static void build_image(void) {
  int64_t n = N, rows = 10;
  uint64_t h[3] = {1, 2, 3};
  double s[4] = {600.0, 5e5, 4e5, 1e7}, t[N] = {300, 310, 320, 330}, dt[N] = {0, 1e-3, -1e-3, 0};
  unsigned char *p = put(image, "HBTRANS2", 8);
  p = put(p, &n, 8), p = put(p, h, sizeof h), p = put(p, s, sizeof s), p = put(p, &rows, 8);
  p = put(p, t, sizeof t), p = put(p, dt, sizeof dt);
  uint64_t sum = hb_fnv1a(HB_FNV_OFFSET, image, (size_t)(p - image));
  put(p, &sum, 8);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static int ready;
  if (!ready) build_image(), ready = 1;
  unsigned char buf[sizeof image + FUZZ_SLACK];
  long len = fuzz_edit_image(image, (long)sizeof image, -1, data, size, buf);
  char path[128];
  if (!fuzz_write("checkpoint.bin", buf, (size_t)len, path, sizeof path)) abort();
  hb_error err = {0};
  run_checkpoint ck;
  double t[N], dt[N];
  int rc = run_checkpoint_read(path, &E, &ck, t, dt, &err);
  if (rc < 0 && !err.msg[0]) abort();
  if (rc == HB_OK) {
    if (!(ck.t_s >= 0 && ck.t_s <= E.duration_s * (1 + 1e-12) + 1e-6) || ck.rows < 0) abort();
    for (int i = 0; i < N; i++)
      if (!(t[i] > 0 && t[i] <= 5000) || !isfinite(dt[i])) abort();
  }
  return 0;
}
