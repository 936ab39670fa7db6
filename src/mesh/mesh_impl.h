/* Internal layout of struct mesh, shared by the files of module mesh only. */
#ifndef HOTBOX_MESH_IMPL_H
#define HOTBOX_MESH_IMPL_H
#include "mesh/mesh.h"

typedef struct mesh_surface {
  char *name;
  hb_int n, cap;
  hb_int *cells;
  int *faces;
} mesh_surface;

struct mesh {
  hb_int num_nodes, cap_nodes;
  double *x; /* 3*num_nodes */
  hb_int num_cells, cap_cells;
  hb_int *cells; /* 8*num_cells */
  int *part;     /* num_cells */
  int num_parts, cap_parts;
  char **part_names;
  int num_surfaces, cap_surfaces;
  mesh_surface *surfaces;
};

/* ---- cell faces by node set (faces.c), for the node-based readers ---------------------- */
/* n ids sorted ascending into out; their hash (a set's, given sorted ids). */
void mesh_ids_sorted(const hb_int *in, int n, hb_int *out);
uint64_t mesh_ids_hash(const hb_int *k, int n);
/* The 4 nodes of cell face cf = 6 * cell + local face, in the face's outward order. */
void mesh_cell_face_nodes(const mesh *m, hb_int cf, hb_int q[4]);
/* Hash of every cell face (6 * cell + local face) keyed by its 4 node ids in any order. */
typedef struct mesh_face_table {
  const mesh *m;
  size_t nslot;
  hb_int *slot; /* 6 * cell + face + 1; 0 = free */
} mesh_face_table;
int mesh_faces_build(const mesh *m, mesh_face_table *t, hb_error *err);
void mesh_faces_free(mesh_face_table *t);
/* The cell faces (6 * cell + face, at most max) whose nodes are q[0..3]; returns how many
 * there are (may exceed max: only max are stored). */
int mesh_faces_find(const mesh_face_table *t, const hb_int q[4], hb_int out[], int max);
/* +1 when the quad q (4 node ids in order) runs like cell face cf (its outward order),
 * -1 when it runs the other way, 0 when it is not a cyclic order of the face's nodes. */
int mesh_faces_winding(const mesh *m, hb_int cf, const hb_int q[4]);

/* ---- node-based readers (mesh_import dispatches on the file extension) ---------------- */
/* CalculiX / Abaqus .inp (read_inp.c). */
int mesh_read_inp(const char *path, mesh **m, hb_error *err);
#ifdef HOTBOX_GMSH
/* Gmsh .msh 2.2 / 4.1, Nastran .bdf / .nas, I-DEAS .unv through the Gmsh library. */
int mesh_read_gmsh(const char *path, mesh **m, hb_error *err);
#endif

#endif
