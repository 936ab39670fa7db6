/* mesh/check — validity and quality of a hexahedral mesh.
 *
 * A trilinear cell is valid when det J > 0 everywhere; we test the 8 Gauss points (what the
 * assembly integrates with) and the 8 corners (where the trilinear det J is most often
 * smallest). "Degenerate" means |det J| <= DEGENERATE_REL * d^3 with d the cell's bounding-box
 * diagonal: for a cube of side h that is a scaled Jacobian of about 4e-11, so only cells that
 * are flat up to rounding are called degenerate. Duplicate cells (same 8 node ids in any
 * order) are found with an open-addressing hash of the sorted node ids, O(cells) expected. */
#include "mesh/mesh_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEGENERATE_REL 1e-12

static double cell_diag(const mesh *m, hb_int c) {
  const double *x = mesh_coords(m);
  const hb_int *cn = mesh_cells(m) + 8 * c;
  double lo[3], hi[3];
  for (int d = 0; d < 3; d++) lo[d] = hi[d] = x[3 * cn[0] + d];
  for (int a = 1; a < 8; a++)
    for (int d = 0; d < 3; d++) {
      double v = x[3 * cn[a] + d];
      lo[d] = v < lo[d] ? v : lo[d];
      hi[d] = v > hi[d] ? v : hi[d];
    }
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
              (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* Fails when det (at local point xi, named by what/k) is not safely positive. */
static int check_det(double det, double thr, const char *what, int k, const double xi[3],
                     hb_error *err) {
  if (det > thr) return HB_OK;
  const char *kind = !isfinite(det) ? "non-finite" : det < -thr ? "inverted" : "degenerate";
  return hb_fail(err, HB_ERR_MESH, "%s cell: det J = %.6g at %s %d (xi = %g, %g, %g)", kind, det,
                 what, k, xi[0], xi[1], xi[2]);
}

int mesh_check_cell(const mesh *m, hb_int c, hb_error *err) {
  double d = cell_diag(m, c), thr = DEGENERATE_REL * d * d * d, J[3][3];
  for (int g = 0; g < 8; g++)
    HB_CALL(check_det(mesh_cell_jacobian(m, c, MESH_GAUSS2[g], J), thr, "Gauss point", g + 1,
                      MESH_GAUSS2[g], err));
  for (int a = 0; a < 8; a++)
    HB_CALL(check_det(mesh_cell_jacobian(m, c, MESH_HEX_NODE_XI[a], J), thr, "corner", a,
                      MESH_HEX_NODE_XI[a], err));
  return HB_OK;
}

/* local[c] = 1-based number of cell c within its part (the order a file lists them in). */
static hb_int *number_within_parts(const mesh *m, hb_error *err) {
  hb_int nc = mesh_num_cells(m);
  int np = mesh_num_parts(m);
  const int *part = mesh_cell_parts(m);
  hb_int *local = hb_calloc((size_t)nc, sizeof *local, err);
  hb_int *count = hb_calloc((size_t)np, sizeof *count, err);
  if (!local || !count) {
    free(local);
    free(count);
    return NULL;
  }
  for (hb_int c = 0; c < nc; c++) local[c] = ++count[part[c]];
  free(count);
  return local;
}

static int fail_at(const mesh *m, const hb_int *local, hb_int c, hb_error *err) {
  return hb_error_prefix(err, "part '%s', cell %lld (mesh cell %lld)",
                         mesh_part_name(m, mesh_cell_parts(m)[c]), (long long)local[c],
                         (long long)c);
}

static int check_indices(const mesh *m, hb_error *err) {
  hb_int nn = mesh_num_nodes(m), nc = mesh_num_cells(m);
  const hb_int *cells = mesh_cells(m);
  const int *part = mesh_cell_parts(m);
  for (hb_int c = 0; c < nc; c++) {
    if (part[c] < 0 || part[c] >= mesh_num_parts(m))
      return hb_fail(err, HB_ERR_MESH, "mesh cell %lld: part id %d out of range", (long long)c,
                     part[c]);
    for (int a = 0; a < 8; a++)
      if (cells[8 * c + a] < 0 || cells[8 * c + a] >= nn)
        return hb_fail(err, HB_ERR_MESH, "mesh cell %lld: node id %lld out of range 0..%lld",
                       (long long)c, (long long)cells[8 * c + a], (long long)nn - 1);
  }
  return HB_OK;
}


/* Two cells with the same node set; slot[] holds cell+1, 0 = empty. */
static int check_duplicates(const mesh *m, const hb_int *local, hb_error *err) {
  hb_int nc = mesh_num_cells(m);
  const hb_int *cells = mesh_cells(m);
  size_t nslot = 16;
  while (nslot < 2 * (size_t)nc) nslot *= 2;
  hb_int *slot = hb_calloc(nslot, sizeof *slot, err);
  if (!slot) return HB_ERR_MEM;
  int rc = HB_OK;
  for (hb_int c = 0; c < nc && rc == HB_OK; c++) {
    hb_int k[8], o[8];
    mesh_ids_sorted(cells + 8 * c, 8, k);
    size_t s = (size_t)mesh_ids_hash(k, 8) & (nslot - 1);
    for (; slot[s]; s = (s + 1) & (nslot - 1)) {
      mesh_ids_sorted(cells + 8 * (slot[s] - 1), 8, o);
      if (memcmp(k, o, sizeof k) != 0) continue;
      hb_int d = slot[s] - 1;
      rc = hb_fail(err, HB_ERR_MESH, "duplicate cell: same 8 nodes as part '%s', cell %lld",
                   mesh_part_name(m, mesh_cell_parts(m)[d]), (long long)local[d]);
      fail_at(m, local, c, err);
      break;
    }
    slot[s] = c + 1;
  }
  free(slot);
  return rc;
}

static int check_surfaces(const mesh *m, hb_error *err) {
  for (int s = 0; s < mesh_num_surfaces(m); s++) {
    hb_int n;
    const hb_int *cells;
    const int *faces;
    mesh_surface_faces(m, s, &n, &cells, &faces);
    for (hb_int i = 0; i < n; i++)
      if (cells[i] < 0 || cells[i] >= mesh_num_cells(m) || faces[i] < 0 || faces[i] > 5)
        return hb_fail(err, HB_ERR_MESH, "surface '%s', face %lld: cell %lld / local face %d "
                       "out of range", mesh_surface_name(m, s), (long long)i + 1,
                       (long long)cells[i], faces[i]);
  }
  return HB_OK;
}

int mesh_check(const mesh *m, hb_error *err) {
  HB_CALL(check_indices(m, err));
  hb_int *local = number_within_parts(m, err);
  if (!local) return HB_ERR_MEM;
  int rc = HB_OK;
  for (hb_int c = 0; c < mesh_num_cells(m) && rc == HB_OK; c++)
    if ((rc = mesh_check_cell(m, c, err)) < 0) fail_at(m, local, c, err);
  if (rc == HB_OK) rc = check_duplicates(m, local, err);
  if (rc == HB_OK) rc = check_surfaces(m, err);
  free(local);
  return rc;
}

/* Scaled Jacobian at the corners (det J / |J_1||J_2||J_3|: 1 for a cube, <= 0 inverted) and
 * the ratio of the longest to the shortest of the 12 edges, for one cell. */
static void cell_quality(const mesh *m, hb_int c, double *sj, double *aspect) {
  static const int edge[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                  {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  const double *x = mesh_coords(m);
  const hb_int *cn = mesh_cells(m) + 8 * c;
  *sj = INFINITY;
  for (int a = 0; a < 8; a++) {
    double J[3][3], len = 1;
    double det = mesh_cell_jacobian(m, c, MESH_HEX_NODE_XI[a], J);
    for (int j = 0; j < 3; j++) len *= sqrt(J[0][j] * J[0][j] + J[1][j] * J[1][j] + J[2][j] * J[2][j]);
    double s = len > 0 ? det / len : 0;
    if (s < *sj) *sj = s;
  }
  double lo = INFINITY, hi = 0;
  for (int e = 0; e < 12; e++) {
    const double *p = x + 3 * cn[edge[e][0]], *q = x + 3 * cn[edge[e][1]];
    double l = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                    (p[2] - q[2]) * (p[2] - q[2]));
    lo = l < lo ? l : lo;
    hi = l > hi ? l : hi;
  }
  *aspect = lo > 0 ? hi / lo : INFINITY;
}

/* A part with no cells reports 0 and 0. part < 0 means every cell. */
void mesh_part_quality(const mesh *m, int part, double *min_scaled_jac, double *max_aspect) {
  const int *cp = mesh_cell_parts(m);
  double sj_min = INFINITY, ar_max = 0;
  int any = 0;
  for (hb_int c = 0; c < mesh_num_cells(m); c++) {
    if (part >= 0 && cp[c] != part) continue;
    double sj, ar;
    cell_quality(m, c, &sj, &ar);
    sj_min = sj < sj_min ? sj : sj_min;
    ar_max = ar > ar_max ? ar : ar_max;
    any = 1;
  }
  if (min_scaled_jac) *min_scaled_jac = any ? sj_min : 0;
  if (max_aspect) *max_aspect = any ? ar_max : 0;
}
