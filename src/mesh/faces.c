/* mesh/faces — a hash of the cell faces keyed by their node sets: how the node-based
 * readers (read_inp.c, read_gmsh.c) turn a face given by its nodes into (cell, local face),
 * and tell boundary faces (one cell) from interior ones (two). */
#include "mesh/mesh_impl.h"

#include <stdlib.h>
#include <string.h>

void mesh_ids_sorted(const hb_int *in, int n, hb_int *out) {
  memcpy(out, in, (size_t)n * sizeof *out);
  for (int i = 1; i < n; i++)
    for (int j = i; j > 0 && out[j - 1] > out[j]; j--) {
      hb_int t = out[j];
      out[j] = out[j - 1];
      out[j - 1] = t;
    }
}

uint64_t mesh_ids_hash(const hb_int *k, int n) {
  uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (int i = 0; i < n; i++) {
    h ^= (uint64_t)k[i] + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h *= 0xbf58476d1ce4e5b9ULL;
  }
  return h ^ (h >> 31);
}

void mesh_cell_face_nodes(const mesh *m, hb_int cf, hb_int q[4]) {
  const hb_int *cn = mesh_cells(m) + 8 * (cf / 6);
  for (int i = 0; i < 4; i++) q[i] = cn[MESH_HEX_FACE[cf % 6][i]];
}

int mesh_faces_build(const mesh *m, mesh_face_table *t, hb_error *err) {
  size_t nf = 6 * (size_t)mesh_num_cells(m);
  memset(t, 0, sizeof *t);
  t->m = m;
  t->nslot = 16;
  while (t->nslot < 2 * nf) t->nslot *= 2;
  t->slot = hb_calloc(t->nslot, sizeof *t->slot, err);
  if (!t->slot) return HB_ERR_MEM;
  for (size_t cf = 0; cf < nf; cf++) {
    hb_int q[4], k[4];
    mesh_cell_face_nodes(m, (hb_int)cf, q);
    mesh_ids_sorted(q, 4, k);
    size_t s = (size_t)mesh_ids_hash(k, 4) & (t->nslot - 1);
    while (t->slot[s]) s = (s + 1) & (t->nslot - 1);
    t->slot[s] = (hb_int)cf + 1;
  }
  return HB_OK;
}

void mesh_faces_free(mesh_face_table *t) {
  free(t->slot);
  memset(t, 0, sizeof *t);
}

int mesh_faces_find(const mesh_face_table *t, const hb_int q[4], hb_int out[], int max) {
  hb_int k[4], o[4], f[4];
  mesh_ids_sorted(q, 4, k);
  int n = 0;
  for (size_t s = (size_t)mesh_ids_hash(k, 4) & (t->nslot - 1); t->slot[s]; s = (s + 1) & (t->nslot - 1)) {
    mesh_cell_face_nodes(t->m, t->slot[s] - 1, f);
    mesh_ids_sorted(f, 4, o);
    if (memcmp(k, o, sizeof k) != 0) continue;
    if (n < max) out[n] = t->slot[s] - 1;
    n++;
  }
  return n;
}

int mesh_faces_winding(const mesh *m, hb_int cf, const hb_int q[4]) {
  hb_int f[4];
  mesh_cell_face_nodes(m, cf, f);
  for (int r = 0; r < 4; r++) {
    int fwd = 1, bwd = 1;
    for (int i = 0; i < 4; i++) {
      fwd &= q[i] == f[(r + i) % 4];
      bwd &= q[i] == f[(r - i + 4) % 4];
    }
    if (fwd) return 1;
    if (bwd) return -1;
  }
  return 0;
}
