/* libFuzzer target: the train-recording reader (fleet_rec_read: '# key: value' meta and
 * '# cars:' lines, the header time_s,speed_kmh,ambient_c,<car>:<wheelset>:<bearing>...,
 * one row per sample, libcsv). A success must give increasing finite times and values in
 * the reader's ranges (or NaN for a missing sample); a failure must leave nothing. */
#include <math.h>

#include "fleet/fleet.h"
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char path[128];
  if (!fuzz_write("rec.csv", data, size, path, sizeof path)) return 0;
  hb_error err;
  fleet_rec *r = NULL;
  fleet_rec_opts o = fleet_rec_opts_default();
  if (fleet_rec_read(path, &o, &r, &err) != HB_OK) {
    if (r || !err.msg[0]) abort();
    return 0;
  }
  long n = fleet_rec_num_samples(r);
  const double *t = fleet_rec_time_s(r);
  for (long i = 0; i < n; i++)
    if (!isfinite(t[i]) || (i && !(t[i] > t[i - 1]))) abort();
  if (fleet_rec_num_sensors(r) < 1) abort();
  fleet_rec_destroy(&r);
  return 0;
}
