/* fem: capacity matrix (fem_capacity), consistent and lumped.
 *   consistent  C_ab = int rho cp N_a N_b dV;  lumped  C_aa = sum_b C_ab (row sums).
 * Exact facts checked:
 *  - sum of all entries of the full symmetric C (off-diagonals of the stored lower triangle
 *    counted twice) = int rho cp (sum_a N_a)^2 dV = sum over parts of rho cp V_part, on a
 *    two-part mesh with non-affine cells (2x2x2 Gauss is exact for det J of a trilinear
 *    map), each part alone (the other's rho cp = 0) and both: 1e-12 relative;
 *  - lumped: one diagonal entry per column, equal to the row sums of the consistent
 *    matrix: 1e-12 relative; its total is rho cp V as well;
 *  - consistent C stored as a sorted lower triangle, symmetric positive definite: dense
 *    Cholesky of the small two-part matrix has positive pivots; on a uniform block
 *    x'Cx / x'x lies in [rho cp V_e / 216, rho cp V_e] for random x (the element matrix
 *    is rho cp V_e times the tensor cube of [1/3 1/6; 1/6 1/3], eigenvalues V_e (1/2, 1/6)^3,
 *    at most 8 cells per node);
 *  - one cell, box a x b x c: C_ab = rho cp V / 216 * (8, 4, 2, 1) for corner pairs at
 *    Hamming distance 0, 1, 2, 3 (the same node, an edge, a face diagonal, the body
 *    diagonal: 1/3^3, 1/3^2 1/6, 1/3 1/6^2, 1/6^3), lumped rho cp V / 8: 1e-14 relative. */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double RC_A = 7800.0 * 460.0, RC_B = 2700.0 * 900.0;

typedef struct csc {
  hb_int n, *colptr, *rowidx;
  double *val;
} csc;

static csc capacity(const fem_problem *p, hb_int n, int lumped) {
  hb_error err;
  csc c = {n, NULL, NULL, NULL};
  CHECK_OK(fem_capacity(p, lumped, &c.colptr, &c.rowidx, &c.val, &err), &err);
  return c;
}

static void csc_free(csc *c) {
  free(c->colptr);
  free(c->rowidx);
  free(c->val);
}

/* Sum of all entries of the full symmetric matrix, and its row sums (may be NULL). */
static double full_sum(const csc *c, double *rows) {
  double s = 0;
  if (rows)
    for (hb_int i = 0; i < c->n; i++) rows[i] = 0;
  for (hb_int j = 0; j < c->n; j++)
    for (hb_int q = c->colptr[j]; q < c->colptr[j + 1]; q++) {
      hb_int i = c->rowidx[q];
      s += i == j ? c->val[q] : 2 * c->val[q];
      if (rows) {
        rows[i] += c->val[q];
        if (i != j) rows[j] += c->val[q];
      }
    }
  return s;
}

static double quad_form(const csc *c, const double *x) {
  double s = 0;
  for (hb_int j = 0; j < c->n; j++)
    for (hb_int q = c->colptr[j]; q < c->colptr[j + 1]; q++) {
      hb_int i = c->rowidx[q];
      s += (i == j ? 1 : 2) * c->val[q] * x[i] * x[j];
    }
  return s;
}

static double entry(const csc *c, hb_int i, hb_int j) {
  if (i < j) {
    hb_int t = i;
    i = j;
    j = t;
  }
  for (hb_int q = c->colptr[j]; q < c->colptr[j + 1]; q++)
    if (c->rowidx[q] == i) return c->val[q];
  return NAN;
}

static unsigned rng_ = 2024;
static double urand(void) { /* in [-1, 1] */
  rng_ = rng_ * 1103515245u + 12345u;
  return ((rng_ >> 8) & 0xffffff) / (double)0xffffff * 2 - 1;
}

/* nx x ny x nz grid of [0,0.1]x[0,0.06]x[0,0.04], interior nodes moved by up to 25% of a
 * cell; cells with i < nx/2 in part "a", the rest in part "b" (sharing the nodes). */
typedef struct {
  int n[3], distort, pa, pb;
} two_part_grid;

static void two_part_point(int i, int j, int k, void *ctx, double x[3]) {
  const two_part_grid *g = ctx;
  const double L[3] = {0.1, 0.06, 0.04};
  int idx[3] = {i, j, k};
  for (int d = 0; d < 3; d++) {
    double u = urand();
    int interior = idx[d] > 0 && idx[d] < g->n[d];
    x[d] = L[d] * (idx[d] + (g->distort && interior ? 0.25 * u : 0)) / g->n[d];
  }
}

static int two_part_part(int i, int j, int k, void *ctx) {
  const two_part_grid *g = ctx;
  (void)j, (void)k;
  return i < g->n[0] / 2 ? g->pa : g->pb;
}

static mesh *two_part_mesh(int nx, int ny, int nz, int distort) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  two_part_grid g = {{nx, ny, nz}, distort, mesh_add_part(m, "a", &err), mesh_add_part(m, "b", &err)};
  CHECK_OK(g.pa, &err);
  CHECK_OK(g.pb, &err);
  fem_test_grid(m, nx, ny, nz, two_part_point, two_part_part, 0, NULL, &g);
  CHECK_OK(mesh_check(m, &err), &err);
  return m;
}

static void set_materials(fem_problem *p, double rca, double rcb) {
  hb_error err;
  fem_material a = {45.0, 0, NULL, NULL, rca > 0 ? 1.0 : 0.0, rca};
  fem_material b = {200.0, 0, NULL, NULL, rcb > 0 ? 1.0 : 0.0, rcb};
  CHECK_OK(fem_set_material(p, 0, &a, &err), &err);
  CHECK_OK(fem_set_material(p, 1, &b, &err), &err);
}

/* Structure: columns sorted, lower triangle, diagonal first and present. */
static int lower_sorted(const csc *c) {
  for (hb_int j = 0; j < c->n; j++) {
    if (c->colptr[j + 1] <= c->colptr[j] || c->rowidx[c->colptr[j]] != j) return 0;
    for (hb_int q = c->colptr[j] + 1; q < c->colptr[j + 1]; q++)
      if (c->rowidx[q] <= c->rowidx[q - 1]) return 0;
  }
  return 1;
}

/* Dense Cholesky of the full matrix; returns the smallest pivot (<= 0: not SPD). */
static double dense_cholesky_min_pivot(const csc *c) {
  hb_int n = c->n;
  double *A = calloc((size_t)(n * n), sizeof *A), minp = INFINITY;
  for (hb_int j = 0; j < n; j++)
    for (hb_int q = c->colptr[j]; q < c->colptr[j + 1]; q++) {
      A[c->rowidx[q] * n + j] = c->val[q];
      A[j * n + c->rowidx[q]] = c->val[q];
    }
  for (hb_int j = 0; j < n; j++) {
    double d = A[j * n + j];
    for (hb_int k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
    minp = fmin(minp, d);
    if (!(d > 0)) break;
    double l = sqrt(d);
    A[j * n + j] = l;
    for (hb_int i = j + 1; i < n; i++) {
      double s = A[i * n + j];
      for (hb_int k = 0; k < j; k++) s -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = s / l;
    }
  }
  free(A);
  return minp;
}

static void two_part_checks(void) {
  hb_error err;
  mesh *m = two_part_mesh(6, 3, 2, 1);
  hb_int n = mesh_num_nodes(m);
  double va = mesh_part_volume(m, 0), vb = mesh_part_volume(m, 1);
  printf("     two-part distorted 6x3x2 mesh: %lld nodes, V_a %.9g m3, V_b %.9g m3\n",
         (long long)n, va, vb);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  const double rc[3][2] = {{RC_A, 0}, {0, RC_B}, {RC_A, RC_B}};
  const char *what[3] = {"part a only", "part b only", "both parts"};
  double *rows = calloc((size_t)n, sizeof *rows);
  for (int t = 0; t < 3; t++) {
    set_materials(p, rc[t][0], rc[t][1]);
    double want = rc[t][0] * va + rc[t][1] * vb;
    csc C = capacity(p, n, 0), D = capacity(p, n, 1);
    char label[128];
    snprintf(label, sizeof label, "%s: sum of consistent C = rho cp V (J/K)", what[t]);
    CHECK_NEAR(full_sum(&C, rows), want, 1e-12 * want, label);
    int low = lower_sorted(&C);
    printf("%s %s: consistent C stored as a sorted lower triangle, %lld entries\n",
           low ? "ok  " : "FAIL", what[t], (long long)C.colptr[n]);
    CHECK(low, "%s: consistent C is a sorted lower triangle", what[t]);
    int diag = 1;
    for (hb_int j = 0; j < n; j++)
      diag &= D.colptr[j] == j && D.rowidx[j] == j;
    diag &= D.colptr[n] == n;
    printf("%s %s: lumped matrix has exactly one diagonal entry per column\n",
           diag ? "ok  " : "FAIL", what[t]);
    CHECK(diag, "%s: lumped is diagonal", what[t]);
    double dmax = 0, rmax = 0;
    for (hb_int j = 0; j < n; j++) {
      dmax = fmax(dmax, fabs(D.val[j] - rows[j]));
      rmax = fmax(rmax, fabs(rows[j]));
    }
    snprintf(label, sizeof label, "%s: max |lumped - row sum of C| / max row sum", what[t]);
    CHECK_NEAR(dmax / rmax, 0, 1e-12, label);
    snprintf(label, sizeof label, "%s: sum of lumped = rho cp V (J/K)", what[t]);
    CHECK_NEAR(full_sum(&D, NULL), want, 1e-12 * want, label);
    if (t == 2) {
      double minp = dense_cholesky_min_pivot(&C);
      printf("%s %s: dense Cholesky of C, smallest pivot %.6g (> 0)\n",
             minp > 0 ? "ok  " : "FAIL", what[t], minp);
      CHECK(minp > 0, "%s: C positive definite", what[t]);
      int pos = 1;
      double *x = calloc((size_t)n, sizeof *x);
      for (int r = 0; r < 200; r++) {
        for (hb_int i = 0; i < n; i++) x[i] = urand();
        pos &= quad_form(&C, x) > 0;
      }
      free(x);
      printf("%s %s: x'Cx > 0 for 200 random x\n", pos ? "ok  " : "FAIL", what[t]);
      CHECK(pos, "%s: x'Cx > 0", what[t]);
    }
    csc_free(&C);
    csc_free(&D);
  }
  free(rows);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

static void rayleigh_checks(void) {
  hb_error err;
  mesh *m = two_part_mesh(5, 4, 3, 0);
  hb_int n = mesh_num_nodes(m);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  set_materials(p, RC_A, RC_A);
  csc C = capacity(p, n, 0);
  double ve = mesh_cell_volume(m, 0), lo = INFINITY, hi = 0;
  double *x = calloc((size_t)n, sizeof *x);
  for (int r = 0; r < 200; r++) {
    double xx = 0;
    for (hb_int i = 0; i < n; i++) {
      x[i] = urand();
      xx += x[i] * x[i];
    }
    double q = quad_form(&C, x) / (xx * RC_A * ve);
    lo = fmin(lo, q);
    hi = fmax(hi, q);
  }
  free(x);
  int ok = lo >= 1.0 / 216 && hi <= 1.0;
  printf("%s uniform 5x4x3 block: x'Cx / (x'x rho cp V_e) in [%.6f, %.6f] within [1/216, 1]\n",
         ok ? "ok  " : "FAIL", lo, hi);
  CHECK(ok, "Rayleigh quotient bounds");
  csc_free(&C);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

static void one_cell_checks(double a, double b, double c) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(1, 1, 1, a, b, c, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {45.0, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  csc C = capacity(p, 8, 0), D = capacity(p, 8, 1);
  const double V = a * b * c, rc = 7800.0 * 460.0;
  const double *x = mesh_coords(m);
  double emax = 0, dmax = 0;
  for (int i = 0; i < 8; i++) {
    for (int j = 0; j <= i; j++) {
      int ham = 0; /* corners differ in ham coordinates */
      for (int d = 0; d < 3; d++) ham += x[3 * i + d] != x[3 * j + d];
      double want = rc * V / 216.0 * (double)(8 >> ham);
      emax = fmax(emax, fabs(entry(&C, i, j) - want) / want);
    }
    dmax = fmax(dmax, fabs(D.val[i] - rc * V / 8) / (rc * V / 8));
  }
  char label[128];
  snprintf(label, sizeof label, "1 cell %gx%gx%g: C_ab = rho cp V/216 (8,4,2,1), rel", a, b, c);
  CHECK_NEAR(emax, 0, 1e-14, label);
  snprintf(label, sizeof label, "1 cell %gx%gx%g: stored entries (36)", a, b, c);
  CHECK_NEAR((double)C.colptr[8], 36, 0, label);
  snprintf(label, sizeof label, "1 cell %gx%gx%g: lumped = rho cp V / 8, rel", a, b, c);
  CHECK_NEAR(dmax, 0, 1e-14, label);
  csc_free(&C);
  csc_free(&D);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  one_cell_checks(1, 1, 1);
  one_cell_checks(0.02, 0.05, 0.3);
  two_part_checks();
  rayleigh_checks();
  return test_summary();
}
