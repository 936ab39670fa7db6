/* Global residual and symmetric tangent (fem_impl.h), assembled by scattering element
 * vectors into R and element matrices into the CSC value array through the precomputed
 * cell maps (fem_pattern.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h"

/* Adds a symmetric local matrix (pairs of local cell nodes la[i], la[j]) to Kx. The pair of
 * two local nodes that are one global node lands on the diagonal twice. */
static void scatter_pair(double *Kx, const hb_int *map, const hb_int *n, int a, int b,
                         double v) {
  Kx[map[fem_sym_index(a, b)]] += (a != b && n[a] == n[b]) ? 2 * v : v;
}

/* Conduction, in blocks of cells: the element matrices of a block computed in parallel
 * (OpenMP; each cell's kernel reads only the problem), then scattered in cell order by one
 * thread, so R, S and Kx are the same bits for any number of threads. A failing cell (det J
 * <= 0) is reported as the serial loop would: the first in cell order, its message made
 * again by one call. */
#define CONDUCTION_BLOCK 2048
typedef struct cell_out {
  double Ke[FEM_NPAIR], re[8], se[8];
  int rc;
} cell_out;

static void conduction_block(const fem_problem *p, hb_int c0, hb_int nb, const double *T,
                             int want_k, int want_s, cell_out *out) {
#pragma omp parallel for schedule(static)
  for (hb_int i = 0; i < nb; i++) {
    double X[8][3], Te[8];
    hb_error local;
    fem_cell_gather(p, c0 + i, T, X, Te);
    out[i].rc = fem_cell_conduction(p, c0 + i, X, Te, want_k ? out[i].Ke : NULL, out[i].re,
                                    want_s ? out[i].se : NULL, &local);
  }
}

static int assemble_conduction(const fem_problem *p, const double *T, double *R, double *S,
                               double *Kx, double *Ka, hb_error *err) {
  const hb_int *cells = mesh_cells(p->m);
  cell_out *out = hb_calloc(CONDUCTION_BLOCK, sizeof *out, err);
  if (!out) return HB_ERR_MEM;
  int rc = HB_OK;
  for (hb_int c0 = 0; c0 < p->nc && rc == HB_OK; c0 += CONDUCTION_BLOCK) {
    hb_int nb = p->nc - c0 < CONDUCTION_BLOCK ? p->nc - c0 : CONDUCTION_BLOCK;
    conduction_block(p, c0, nb, T, Kx != NULL, S != NULL, out);
    for (hb_int i = 0; i < nb && rc == HB_OK; i++) {
      hb_int c = c0 + i;
      if (out[i].rc < 0) { /* the message, from one serial call */
        double X[8][3], Te[8], re[8];
        fem_cell_gather(p, c, T, X, Te);
        rc = fem_cell_conduction(p, c, X, Te, NULL, re, NULL, err);
        if (rc >= 0) rc = hb_fail(err, HB_ERR_NUMERIC, "conduction failed at cell %lld",
                                  (long long)c);
        break;
      }
      const hb_int *n = cells + 8 * c;
      for (int a = 0; a < 8; a++) R[n[a]] += out[i].re[a];
      if (S)
        for (int a = 0; a < 8; a++) S[n[a]] += out[i].se[a];
      if (!Kx) continue;
      const hb_int *map = p->cellmap + FEM_NPAIR * c;
      for (int b = 0; b < 8; b++)
        for (int a = 0; a <= b; a++) {
          double v = out[i].Ke[fem_sym_index(a, b)];
          scatter_pair(Kx, map, n, a, b, v);
          if (Ka) scatter_pair(Ka, map, n, a, b, fabs(v));
        }
    }
  }
  free(out);
  return rc;
}

static int assemble_source(const fem_problem *p, const fem_load *ld, double *R, double *S,
                           fem_eval *ev, hb_error *err) {
  const hb_int *cells = mesh_cells(p->m);
  const int *cp = mesh_cell_parts(p->m);
  for (hb_int c = 0; c < p->nc; c++) {
    if (cp[c] != ld->target) continue;
    double X[8][3], fe[8], pw;
    fem_cell_gather(p, c, NULL, X, NULL);
    HB_CALL(fem_load_cell(p, ld, c, X, fe, &pw, err));
    for (int a = 0; a < 8; a++) {
      R[cells[8 * c + a]] += fe[a];
      if (S) S[cells[8 * c + a]] += fabs(fe[a]);
      ev->power_scale += fabs(fe[a]);
    }
  }
  return HB_OK;
}

static int assemble_face_load(const fem_problem *p, const fem_load *ld, const double *T,
                              double *R, double *S, double *Kx, fem_eval *ev, hb_error *err) {
  const hb_int *cells = mesh_cells(p->m);
  hb_int nf;
  const hb_int *fc;
  const int *ff;
  mesh_surface_faces(p->m, ld->target, &nf, &fc, &ff);
  for (hb_int j = 0; j < nf; j++) {
    hb_int c = fc[j];
    int f = ff[j];
    double X[8][3], Te[8], fe[4], ke[4][4], pw;
    fem_cell_gather(p, c, T, X, Te);
    HB_CALL(fem_load_face(p, ld, c, f, X, Te, fe, Kx ? ke : NULL, &pw, &ev->bad_radiation,
                          err));
    const hb_int *n = cells + 8 * c;
    const int *lf = MESH_HEX_FACE[f];
    for (int i = 0; i < 4; i++) {
      R[n[lf[i]]] += fe[i];
      if (S) S[n[lf[i]]] += fabs(fe[i]);
      ev->power_scale += fabs(fe[i]);
    }
    if (!Kx || ld->kind == FEM_LOAD_FLUX) continue;
    const hb_int *map = p->cellmap + FEM_NPAIR * c;
    for (int i = 0; i < 4; i++)
      for (int k = i; k < 4; k++) scatter_pair(Kx, map, n, lf[i], lf[k], ke[i][k]);
  }
  return HB_OK;
}

/* Surface pairs: constant element matrices of the A/B overlaps (fem_pair.c). */
static void assemble_pairs(const fem_problem *p, const double *T, double *R, double *S,
                           double *Kx) {
  for (int i = 0; i < p->npairs; i++)
    for (hb_int k = 0; k < p->pairs[i].nseg; k++) {
      const fem_pair_seg *sg = &p->pairs[i].seg[k];
      double re[8], se[8];
      fem_pair_seg_residual(sg, T, re, se);
      for (int a = 0; a < 8; a++) {
        R[sg->node[a]] += re[a];
        if (S) S[sg->node[a]] += se[a];
      }
      if (!Kx) continue;
      for (int b = 0; b < 8; b++)
        for (int a = 0; a <= b; a++)
          scatter_pair(Kx, sg->map, sg->node, a, b, sg->Ke[fem_sym_index(a, b)]);
    }
}

/* Power into a lumped node: R_n -= P (lumped nodes, fem_lumped.c). */
static void assemble_node_power(const fem_problem *p, const fem_load *ld, double *R, double *S,
                                fem_eval *ev) {
  R[p->nn + ld->node] -= ld->value;
  if (S) S[p->nn + ld->node] += fabs(ld->value);
  ev->power_scale += fabs(ld->value);
}

/* ---- the conduction matrix, when it does not depend on T ------------------------------- */

/* y += A x, or y += A |x| (absolute), A symmetric by its lower triangle. */
static void symv_add(hb_int n, const hb_int *colptr, const hb_int *rowidx, const double *val,
                     const double *x, int absolute, double *y) {
  for (hb_int j = 0; j < n; j++) {
    double xj = absolute ? fabs(x[j]) : x[j], yj = 0;
    for (hb_int q = colptr[j]; q < colptr[j + 1]; q++) {
      hb_int i = rowidx[q];
      double a = val[q];
      y[i] += a * xj;
      if (i != j) yj += a * (absolute ? fabs(x[i]) : x[i]);
    }
    y[j] += yj;
  }
}

void fem_symv(hb_int n, const hb_int *colptr, const hb_int *rowidx, const double *val,
              const double *x, double *y) {
  memset(y, 0, (size_t)n * sizeof *y);
  symv_add(n, colptr, rowidx, val, x, 0, y);
}

void fem_conduction_clear(fem_problem *p) {
  free(p->Kc);
  free(p->Ka);
  p->Kc = p->Ka = NULL;
}

static int conduction_is_linear(const fem_problem *p) {
  for (int i = 0; i < p->np; i++)
    if (p->mat[i].set && p->mat[i].m.k_table_n > 0) return 0;
  return p->cellmap != NULL;
}

/* The element matrices of every cell summed once into the pattern, and their magnitudes
 * (Ka = sum over cells of |Ke|). Like the pattern, a cache of a const problem that changes
 * no result beyond rounding (fem_pattern_ensure's cast). */
static int conduction_matrix(const fem_problem *cp, hb_error *err) {
  fem_problem *p = (fem_problem *)cp;
  double *Kc = hb_calloc((size_t)p->nnz, sizeof *Kc, err);
  double *Ka = hb_calloc((size_t)p->nnz, sizeof *Ka, err);
  double *T0 = hb_calloc((size_t)p->ndof, sizeof *T0, err);
  double *R0 = hb_calloc((size_t)p->ndof, sizeof *R0, err);
  int rc = Kc && Ka && T0 && R0 ? assemble_conduction(p, T0, R0, NULL, Kc, Ka, err) : HB_ERR_MEM;
  free(T0), free(R0);
  if (rc < 0) {
    free(Kc), free(Ka);
    return rc;
  }
  p->Kc = Kc;
  p->Ka = Ka;
  return HB_OK;
}

/* Conduction's part of R, S and Kx. With k constant everywhere, by the stored matrices:
 * R = K T, S = Ka |T| (the cell loop's sum over cells and nodes of |Ke_ab T_b|, exactly, as
 * |Ke_ab T_b| = |Ke_ab| |T_b|), Kx = K; the cell loop recomputed every cell's geometry (five
 * times the cost). Else cell by cell. */
static int add_conduction(const fem_problem *p, const double *T, double *R, double *S,
                          double *Kx, hb_error *err) {
  if (!conduction_is_linear(p)) return assemble_conduction(p, T, R, S, Kx, NULL, err);
  if (!p->Kc) HB_CALL(conduction_matrix(p, err));
  symv_add(p->ndof, p->colptr, p->rowidx, p->Kc, T, 0, R);
  if (S) symv_add(p->ndof, p->colptr, p->rowidx, p->Ka, T, 1, S);
  if (Kx) memcpy(Kx, p->Kc, (size_t)p->nnz * sizeof *Kx);
  return HB_OK;
}

int fem_assemble(const fem_problem *p, const double *T, double *R, double *S, double *Kx,
                 fem_eval *ev, hb_error *err) {
  memset(R, 0, (size_t)p->ndof * sizeof *R);
  if (S) memset(S, 0, (size_t)p->ndof * sizeof *S);
  if (Kx) memset(Kx, 0, (size_t)p->nnz * sizeof *Kx);
  ev->power_scale = 0;
  ev->bad_radiation = 0;
  HB_CALL(add_conduction(p, T, R, S, Kx, err));
  assemble_pairs(p, T, R, S, Kx);
  for (int i = 0; i < p->nloads; i++) {
    const fem_load *ld = &p->loads[i];
    if (ld->kind == FEM_LOAD_SOURCE)
      HB_CALL(assemble_source(p, ld, R, S, ev, err));
    else if (ld->kind == FEM_LOAD_FILM_NODE)
      HB_CALL(fem_lumped_assemble_film(p, ld, T, R, S, Kx, &ev->power_scale, err));
    else if (ld->kind == FEM_LOAD_NODE_POWER)
      assemble_node_power(p, ld, R, S, ev);
    else
      HB_CALL(assemble_face_load(p, ld, T, R, S, Kx, ev, err));
  }
  return HB_OK;
}
