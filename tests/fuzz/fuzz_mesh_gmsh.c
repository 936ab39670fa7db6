/* libFuzzer target for the Gmsh-based readers (src/mesh/read_gmsh.c: .msh 2.2/4.1, Nastran
 * .bdf, I-DEAS .unv): the input's first byte picks the format (modulo 3), the rest becomes
 * m.msh, m.bdf or m.unv in a private temporary directory (fuzz_util.h, removed at exit) and
 * is imported with default options; a success must pass mesh_check, a failure must leave the
 * mesh NULL with a message (fuzz_mesh.h). Gmsh's parser is not instrumented (a system
 * library): coverage feedback comes from read_gmsh.c only, so this mostly exercises what hotbox
 * does with what Gmsh returns, and Gmsh's own crashes on malformed files. Build and run: tests/fuzz/README.md. */
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static const char *const name[3] = {"m.msh", "m.bdf", "m.unv"};
  if (size < 1) return 0;
  fuzz_mesh_import_checked(name[data[0] % 3], data + 1, size - 1, NULL);
  return 0;
}
