/* mesh/faces — a hash of the cell faces keyed by their node sets: how the node-based
 * readers (read_inp.c, read_gmsh.c) turn a face given by its nodes into (cell, local face),
 * and tell boundary faces (one cell) from interior ones (two). */
#include "mesh/mesh_impl.h"

#include <stdlib.h>
#include <string.h>

static void sort4(const hb_int q[4], hb_int k[4]) {
  memcpy(k, q, 4 * sizeof *k);
  for (int i = 1; i < 4; i++)
    for (int j = i; j > 0 && k[j - 1] > k[j]; j--) {
      hb_int t = k[j];
      k[j] = k[j - 1];
      k[j - 1] = t;
    }
}

static size_t hash4(const hb_int k[4]) {
  uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (int i = 0; i < 4; i++) {
    h ^= (uint64_t)k[i] + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h *= 0xbf58476d1ce4e5b9ULL;
  }
  return (size_t)(h ^ (h >> 31));
}

static void face_nodes(const mesh *m, hb_int cf, hb_int q[4]) {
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
    face_nodes(m, (hb_int)cf, q);
    sort4(q, k);
    size_t s = hash4(k) & (t->nslot - 1);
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
  sort4(q, k);
  int n = 0;
  for (size_t s = hash4(k) & (t->nslot - 1); t->slot[s]; s = (s + 1) & (t->nslot - 1)) {
    face_nodes(t->m, t->slot[s] - 1, f);
    sort4(f, o);
    if (memcmp(k, o, sizeof k) != 0) continue;
    if (n < max) out[n] = t->slot[s] - 1;
    n++;
  }
  return n;
}

int mesh_faces_winding(const mesh *m, hb_int cf, const hb_int q[4]) {
  hb_int f[4];
  face_nodes(m, cf, f);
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
