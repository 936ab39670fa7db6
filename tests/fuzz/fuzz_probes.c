/* libFuzzer target: the probe CSV reader (mesh_probes_read_csv: name,part,x_m,y_m,z_m
 * [,description], libcsv). A success must give finite coordinates and NUL-terminated names;
 * a failure must leave no array and say why. Successes are also located in a unit block. */
#include <math.h>

#include "fuzz_util.h"
#include "mesh/mesh.h"

static mesh *block;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  hb_error err;
  if (!block && mesh_block(2, 2, 2, 1, 1, 1, &block, &err) < 0) abort();
  char path[128];
  if (!fuzz_write("probes.csv", data, size, path, sizeof path)) return 0;
  mesh_probe *pr = NULL;
  int n = 0;
  if (mesh_probes_read_csv(path, &pr, &n, &err) != HB_OK) {
    if (pr || !err.msg[0]) abort();
    return 0;
  }
  for (int i = 0; i < n; i++) {
    for (int d = 0; d < 3; d++)
      if (!isfinite(pr[i].x[d])) abort();
    if (!memchr(pr[i].name, 0, sizeof pr[i].name) || !memchr(pr[i].part, 0, sizeof pr[i].part))
      abort();
  }
  (void)mesh_probes_locate(block, pr, n, &err); /* outside the block: an error, not a crash */
  free(pr);
  return 0;
}
