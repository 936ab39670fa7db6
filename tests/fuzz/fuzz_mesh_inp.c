/* libFuzzer target for the .inp reader (src/mesh/read_inp.c): the input bytes become m.inp in
 * a private temporary directory (fuzz_util.h, removed at exit) and are imported with default
 * options; a success must pass mesh_check, a failure must leave the mesh NULL with a message
 * (fuzz_mesh.h). Build and run: tests/fuzz/README.md. */
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_mesh_import_checked("m.inp", data, size, NULL);
  return 0;
}
