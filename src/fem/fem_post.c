/* Capacity matrix, the residual and tangent for callers (fem_tangent), cell heat fluxes.
 *   consistent  C_ab = sum_g w_g detJ_g rho cp N_a N_b      (2x2x2 Gauss, exact for the
 *                                                            trilinear map's polynomial)
 *   lumped      C_aa = sum_b C_ab = sum_g w_g detJ_g rho cp N_a   (row sum)
 *   flux        |q| = k(T_0) |sum_a G_a(0) T_a| at the cell centre xi = 0 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

static void cell_capacity(const fem_problem *p, hb_int c, double Me[FEM_NPAIR],
                          double lump[8]) {
  const fem_material *mat = &p->mat[mesh_cell_parts(p->m)[c]].m;
  double rc = mat->rho_kg_m3 * mat->cp_j_kgk, X[8][3], G[8][3];
  fem_cell_gather(p, c, NULL, X, NULL);
  memset(Me, 0, FEM_NPAIR * sizeof *Me);
  memset(lump, 0, 8 * sizeof *lump);
  for (int g = 0; g < 8; g++) {
    const double *N = p->ref.N[g];
    double w = rc * fem_cell_gradients(X, p->ref.dN[g], G);
    for (int b = 0; b < 8; b++) {
      lump[b] += w * N[b];
      for (int a = 0; a <= b; a++) Me[fem_sym_index(a, b)] += w * N[a] * N[b];
    }
  }
}

static int alloc_csc(hb_int n, hb_int nnz, hb_int **colptr, hb_int **rowidx, double **val,
                     hb_error *err) {
  *colptr = calloc((size_t)n + 1, sizeof **colptr);
  *rowidx = calloc((size_t)(nnz > 0 ? nnz : 1), sizeof **rowidx);
  *val = calloc((size_t)(nnz > 0 ? nnz : 1), sizeof **val);
  if (*colptr && *rowidx && *val) return HB_OK;
  free(*colptr);
  free(*rowidx);
  free(*val);
  *colptr = *rowidx = NULL;
  *val = NULL;
  return hb_fail(err, HB_ERR_MEM, "fem_capacity: out of memory (%lld entries)", (long long)nnz);
}

int fem_capacity(const fem_problem *p, int lumped, hb_int **colptr, hb_int **rowidx,
                 double **val, hb_error *err) {
  *colptr = *rowidx = NULL;
  *val = NULL;
  HB_CALL(fem_check_materials(p, err));
  HB_CALL(fem_pattern_ensure(p, err));
  hb_int n = p->ndof;
  HB_CALL(alloc_csc(n, lumped ? n : p->nnz, colptr, rowidx, val, err));
  const hb_int *cells = mesh_cells(p->m);
  double *v = *val;
  for (hb_int c = 0; c < p->nc; c++) {
    double Me[FEM_NPAIR], lump[8];
    cell_capacity(p, c, Me, lump);
    const hb_int *nd = cells + 8 * c;
    if (lumped) {
      for (int a = 0; a < 8; a++) v[nd[a]] += lump[a];
      continue;
    }
    const hb_int *map = p->cellmap + FEM_NPAIR * c;
    for (int b = 0; b < 8; b++)
      for (int a = 0; a <= b; a++)
        v[map[fem_sym_index(a, b)]] += (a != b && nd[a] == nd[b]) ? 2 * Me[fem_sym_index(a, b)]
                                                              : Me[fem_sym_index(a, b)];
  }
  for (int k = 0; k < p->nlumped; k++) /* a lumped node's column holds its diagonal only */
    v[lumped ? p->nn + k : p->colptr[p->nn + k]] = p->lumped[k].capacity_j_k;
  if (lumped) {
    for (hb_int j = 0; j <= n; j++) (*colptr)[j] = j;
    for (hb_int j = 0; j < n; j++) (*rowidx)[j] = j;
  } else {
    memcpy(*colptr, p->colptr, ((size_t)n + 1) * sizeof **colptr);
    memcpy(*rowidx, p->rowidx, (size_t)p->nnz * sizeof **rowidx);
  }
  return HB_OK;
}

static int tangent_values(const fem_problem *p, const double *T, double *R, hb_int **colptr,
                          hb_int **rowidx, double **val, hb_error *err) {
  fem_eval ev;
  if (!colptr) return fem_assemble(p, T, R, NULL, NULL, &ev, err);
  HB_CALL(alloc_csc(p->ndof, p->nnz, colptr, rowidx, val, err));
  memcpy(*colptr, p->colptr, ((size_t)p->ndof + 1) * sizeof **colptr);
  memcpy(*rowidx, p->rowidx, (size_t)p->nnz * sizeof **rowidx);
  int rc = fem_assemble(p, T, R, NULL, *val, &ev, err);
  if (rc < 0) {
    free(*colptr);
    free(*rowidx);
    free(*val);
    *colptr = *rowidx = NULL;
    *val = NULL;
  }
  return rc;
}

int fem_tangent(const fem_problem *p, const double *temp_k, double *resid, hb_int **colptr,
                hb_int **rowidx, double **val, hb_error *err) {
  if (colptr) *colptr = NULL;
  if (rowidx) *rowidx = NULL;
  if (val) *val = NULL;
  if ((colptr == NULL) != (rowidx == NULL) || (colptr == NULL) != (val == NULL))
    return hb_fail(err, HB_ERR_VALUE, "fem_tangent: colptr, rowidx and val: all or none");
  HB_CALL(fem_check_materials(p, err));
  HB_CALL(fem_pattern_ensure(p, err));
  double *R = resid ? resid : hb_calloc((size_t)p->ndof, sizeof *R, err);
  if (!R) return HB_ERR_MEM;
  int rc = tangent_values(p, temp_k, R, colptr, rowidx, val, err);
  if (R != resid) free(R);
  return rc;
}

int fem_cell_flux(const fem_problem *p, const double *temp_k, double *flux_w_m2,
                  hb_error *err) {
  HB_CALL(fem_check_materials(p, err));
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++) {
    double X[8][3], Te[8], G[8][3], g[3] = {0, 0, 0}, t = 0;
    fem_cell_gather(p, c, temp_k, X, Te);
    double det = fem_cell_gradients(X, p->ref.dN0, G);
    if (!(det > 0))
      return hb_fail(err, HB_ERR_MESH, "part '%s' cell %lld: det J = %g <= 0 at the centre",
                     mesh_part_name(p->m, cp[c]), (long long)c, det);
    for (int a = 0; a < 8; a++) {
      t += p->ref.N0[a] * Te[a];
      for (int i = 0; i < 3; i++) g[i] += G[a][i] * Te[a];
    }
    double k = fem_material_k(&p->mat[cp[c]].m, t);
    flux_w_m2[c] = k * sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  }
  return HB_OK;
}
