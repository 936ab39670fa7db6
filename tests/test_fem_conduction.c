/* The stored conduction matrix (fem_assemble.c: with every conductivity constant, R = K T
 * by the matrix summed once, not cell by cell) against the element loop, and the physics
 * K must have:
 * - a steel block with a flux, a film and radiation at a non-uniform field: residual,
 *   tangent and the rounding scale S (sum of |terms| per node, fem_assemble) equal those of
 *   the same block whose k is a (flat) table, which goes cell by cell, within 1e-12 of their
 *   scales;
 * - conservation: the rows of K sum to zero (1'K T = 0 for any T, no loads), and a field
 *   linear in x leaves every interior node in balance (the patch test);
 * - the stored matrix follows the problem: k changed by fem_set_material, and a lumped node
 *   (a new pattern) added after it was built. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem_impl.h" /* fem_assemble: the rounding scale S */
#include "fem_testutil.h"

static const double K0 = 46.6;

/* table 0: constant k (the stored matrix); 1: the same k as a flat table (cell by cell) */
static fem_problem *block(const mesh *m, double k, int table, int loads, hb_error *err) {
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, err), err);
  double tab_t[] = {250.0, 700.0}, tab_k[] = {k, k};
  fem_material mat = {k, table ? 2 : 0, tab_t, tab_k, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, err), err);
  if (!loads) return p;
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), 3e4, NULL, NULL, err), err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), 40, 293.15, NULL, NULL, err), err);
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "ymax"), 0.8, 293.15, err), err);
  return p;
}

typedef struct tangent {
  hb_int n, *cp, *ri;
  double *R, *val, *S;
} tangent;

static tangent tangent_at(const fem_problem *p, const double *T) {
  hb_error err;
  tangent t = {fem_num_dofs(p), NULL, NULL, NULL, NULL, NULL};
  t.R = calloc((size_t)t.n, sizeof *t.R);
  CHECK_OK(fem_tangent(p, T, t.R, &t.cp, &t.ri, &t.val, &err), &err);
  double *R2 = calloc((size_t)t.n, sizeof *R2);
  t.S = calloc((size_t)t.n, sizeof *t.S);
  fem_eval ev;
  CHECK_OK(fem_assemble(p, T, R2, t.S, NULL, &ev, &err), &err);
  free(R2);
  return t;
}

static void tangent_free(tangent *t) {
  free(t->cp), free(t->ri), free(t->R), free(t->val), free(t->S);
}

static double max_abs(const double *x, hb_int n) {
  double s = 0;
  for (hb_int i = 0; i < n; i++) s = fmax(s, fabs(x[i]));
  return s;
}

/* stored (a) against cell by cell (b): residual and tangent, relative to their scales */
static void same(const tangent *a, const tangent *b, const char *what) {
  CHECK(a->n == b->n && a->cp[a->n] == b->cp[b->n], "%s: same pattern", what);
  double dr = 0, dk = 0, ds = 0;
  for (hb_int i = 0; i < a->n; i++) {
    dr = fmax(dr, fabs(a->R[i] - b->R[i]));
    ds = fmax(ds, fabs(a->S[i] - b->S[i]));
  }
  hb_int nnz = b->cp[b->n];
  for (hb_int q = 0; q < nnz; q++) dk = fmax(dk, fabs(a->val[q] - b->val[q]));
  char label[160];
  snprintf(label, sizeof label, "%s: residual, stored K - cell loop / max|R|", what);
  CHECK_NEAR(dr / max_abs(b->R, b->n), 0, 1e-12, label);
  snprintf(label, sizeof label, "%s: tangent, stored K - cell loop / max|K|", what);
  CHECK_NEAR(dk / max_abs(b->val, nnz), 0, 1e-12, label);
  snprintf(label, sizeof label, "%s: rounding scale S, stored - cell loop / max S", what);
  CHECK_NEAR(ds / max_abs(b->S, b->n), 0, 1e-12, label);
}

static void conservation(const mesh *m, const double *T) {
  hb_error err;
  fem_problem *p = block(m, K0, 0, 0, &err);
  hb_int n = mesh_num_nodes(m);
  double *R = calloc((size_t)n, sizeof *R), sum = 0, scale = 0;
  CHECK_OK(fem_tangent(p, T, R, NULL, NULL, NULL, &err), &err);
  for (hb_int i = 0; i < n; i++) sum += R[i], scale += fabs(R[i]);
  CHECK_NEAR(sum / scale, 0, 1e-12, "no loads: sum of K T / sum |K T| (rows of K sum to 0)");
  const double *x = mesh_coords(m);
  double *L = calloc((size_t)n, sizeof *L), worst = 0, lscale = 0;
  for (hb_int i = 0; i < n; i++) L[i] = 300 + 500 * x[3 * i];
  CHECK_OK(fem_tangent(p, L, R, NULL, NULL, NULL, &err), &err);
  for (hb_int i = 0; i < n; i++) {
    const double *xi = x + 3 * i;
    int boundary = xi[0] < 1e-9 || xi[0] > 0.3 - 1e-9 || xi[1] < 1e-9 || xi[1] > 0.12 - 1e-9 ||
                   xi[2] < 1e-9 || xi[2] > 0.1 - 1e-9;
    if (boundary)
      lscale = fmax(lscale, fabs(R[i]));
    else
      worst = fmax(worst, fabs(R[i]));
  }
  CHECK(lscale > 1, "the linear field's boundary nodes carry its flux (max %g W)", lscale);
  CHECK_NEAR(worst / lscale, 0, 1e-12, "linear field: interior |K T| / boundary |K T| (patch)");
  free(R), free(L);
  fem_problem_destroy(&p);
}

int main(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(15, 6, 5, 0.3, 0.12, 0.1, &m, &err), &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n + 1, sizeof *T);
  const double *x = mesh_coords(m);
  for (hb_int i = 0; i < n; i++)
    T[i] = 320 + 150 * x[3 * i] + 40 * sin(20 * x[3 * i + 1]) * x[3 * i + 2];
  T[n] = 330; /* the lumped node, once added */

  fem_problem *a = block(m, K0, 0, 1, &err), *b = block(m, K0, 1, 1, &err);
  tangent ta = tangent_at(a, T), tb = tangent_at(b, T);
  same(&ta, &tb, "k constant");
  tangent ta2 = tangent_at(a, T); /* the stored matrix, reused */
  CHECK(!memcmp(ta.R, ta2.R, (size_t)n * sizeof *ta.R), "second residual, same bits");
  tangent_free(&ta2), tangent_free(&ta), tangent_free(&tb);

  fem_material doubled = {2 * K0, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(a, 0, &doubled, &err), &err);
  fem_problem_destroy(&b);
  b = block(m, 2 * K0, 1, 1, &err);
  ta = tangent_at(a, T), tb = tangent_at(b, T);
  same(&ta, &tb, "k doubled after the first residual");
  tangent_free(&ta), tangent_free(&tb);

  int node = -1;
  fem_problem *pp[2] = {a, b};
  for (int k = 0; k < 2; k++) {
    CHECK_OK(fem_add_lumped_node(pp[k], "air", 100, &node, &err), &err);
    CHECK_OK(fem_add_film_to_node(pp[k], mesh_find_surface(m, "ymin"), 25, node, &err),
             &err);
  }
  ta = tangent_at(a, T), tb = tangent_at(b, T);
  same(&ta, &tb, "a lumped node added (new pattern)");
  tangent_free(&ta), tangent_free(&tb);

  conservation(m, T);
  fem_problem_destroy(&a);
  fem_problem_destroy(&b);
  free(T);
  mesh_destroy(&m);
  return test_summary();
}
