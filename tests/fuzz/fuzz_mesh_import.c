/* libFuzzer target for mesh_import: the input bytes become m.obj in a private temporary
 * directory (fuzz_util.h; assimp picks its importer by extension; the directory keeps `mtllib`
 * lines from reading anyone else's files), which is imported with default options (bond_all
 * toggled by the first byte's low bit, to reach the cross-part merge) and destroyed. A
 * successful import must also pass mesh_check, and a failed one must leave the mesh NULL with
 * a message (fuzz_mesh.h). Build and run: tests/fuzz/README.md. */
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  mesh_import_opts opts = {.bond_all = size > 0 && (data[0] & 1)};
  fuzz_mesh_import_checked("m.obj", data, size, &opts);
  return 0;
}
