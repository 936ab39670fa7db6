/* Shared by the mesh-reader fuzz targets (fuzz_mesh_import, fuzz_mesh_inp, fuzz_mesh_gmsh):
 * the input written as scratch/name (fuzz_util.h) and imported with opts (NULL: defaults);
 * the contract every reader keeps: a success passes mesh_check, a failure leaves the mesh
 * NULL with a message. A broken contract aborts (a finding). */
#ifndef HOTBOX_FUZZ_MESH_H
#define HOTBOX_FUZZ_MESH_H
#include "fuzz_util.h"
#include "mesh/mesh.h"

static inline void fuzz_mesh_import_checked(const char *name, const uint8_t *data, size_t size,
                                            const mesh_import_opts *opts) {
  char path[128];
  if (!fuzz_write(name, data, size, path, sizeof path)) abort();
  hb_error err = {0};
  mesh *m = NULL;
  int rc = mesh_import(path, opts, &m, &err);
  if (rc < 0 && (m != NULL || err.msg[0] == 0)) abort();
  if (rc == HB_OK && mesh_check(m, &err) < 0) abort();
  mesh_destroy(&m);
}
#endif
