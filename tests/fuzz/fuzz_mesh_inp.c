/* libFuzzer target for the .inp reader (src/mesh/read_inp.c): the input bytes become m.inp in
 * a private temporary directory (fuzz_util.h, removed at exit) and are imported with default
 * options; a success must pass mesh_check, a failure must leave the mesh NULL with a message.
 * Build and run: tests/fuzz/README.md. */
#include "fuzz_util.h"
#include "mesh/mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char path[128];
  if (!fuzz_write("m.inp", data, size, path, sizeof path)) abort();
  hb_error err = {0};
  mesh *m = NULL;
  int rc = mesh_import(path, NULL, &m, &err);
  if (rc < 0 && (m != NULL || err.msg[0] == 0)) abort();
  if (rc == HB_OK && mesh_check(m, &err) < 0) abort();
  mesh_destroy(&m);
  return 0;
}
