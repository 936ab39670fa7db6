/* libFuzzer target: the operating-profile reader (case_profile_read: CSV through libcsv,
 * time_s, speed_kmh, ambient_c columns, commented preamble). A success must give a profile
 * whose points are finite and increasing in time; a failure must leave it NULL. */
#include <math.h>

#include "case/case.h"
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char path[128];
  if (!fuzz_write("profile.csv", data, size, path, sizeof path)) return 0;
  hb_error err;
  case_profile *p = NULL;
  if (case_profile_read(path, &p, &err) != HB_OK) {
    if (p || !err.msg[0]) abort(); /* a failure leaves nothing and says why */
    return 0;
  }
  int n = case_profile_num_points(p);
  if (n < 1) abort();
  double t_end = case_profile_duration_s(p), v, amb, t_prev = -INFINITY;
  if (!isfinite(t_end) || t_end < 0) abort();
  for (int i = 0; i < n; i++) {
    double t;
    case_profile_point(p, i, &t, &v, &amb);
    if (!(t > t_prev) || !isfinite(v) || !isfinite(amb)) abort();
    t_prev = t;
  }
  for (int k = 0; k <= 16; k++) {
    case_profile_at(p, t_end * k / 16, &v, &amb);
    if (!isfinite(v) || !isfinite(amb) || v < 0 || amb <= 0) abort();
  }
  case_profile_destroy(&p);
  return 0;
}
