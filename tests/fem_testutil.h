/* Helpers shared by the fem tests (tests/test_fem_*.c). */
#ifndef HOTBOX_FEM_TESTUTIL_H
#define HOTBOX_FEM_TESTUTIL_H
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/fem.h"
#include "mesh/mesh.h"
#include "testutil.h"

/* HOTBOX_TEST_FEM_METHOD=amg (the *_amg variants of the fem tests, CMakeLists.txt): the
 * steady solves of fem_test_solve go through AMG-PCG. */
static inline int fem_test_amg(void) {
  const char *m = getenv("HOTBOX_TEST_FEM_METHOD");
  return m && strcmp(m, "amg") == 0;
}

/* Under HOTBOX_TEST_FEM_METHOD=amg: the field T solved by AMG equals the direct solve's
 * within 1e-6 K (issue 14). */
static inline void fem_test_agrees_with_direct(fem_problem *p, const mesh *m, double t0,
                                               const double *T, const char *what) {
  hb_error err;
  fem_stats st;
  hb_int n = fem_num_dofs(p);
  double *Td = malloc((size_t)n * sizeof *Td), dmax = 0;
  for (hb_int i = 0; i < n; i++) Td[i] = i < mesh_num_nodes(m) ? t0 : T[i];
  fem_steady_opts od = {.method = FEM_METHOD_DIRECT};
  CHECK_OK(fem_solve_steady(p, &od, Td, &st, &err), &err);
  for (hb_int i = 0; i < n; i++) dmax = fmax(dmax, fabs(T[i] - Td[i]));
  char label[200];
  snprintf(label, sizeof label, "%s: AMG field - direct field, max over %lld unknowns (K)", what,
           (long long)n);
  CHECK_NEAR(dmax, 0, 1e-6, label);
  free(Td);
}

/* What a path-specific check expects of fem_test_solve's path: fresh preconditioners (the
 * factorisations, or the AMG hierarchies), symbolic analyses of a new pattern (AMG has
 * none), Newton steps of a linear problem (the direct solve is exact: the second step only
 * confirms; AMG-PCG stops each step at 1e-4 of the residual: 4), and how close a field the
 * elements reproduce exactly comes out (the direct solve's rounding, or AMG's Newton
 * tolerance utol_k = 1e-8 K). */
static inline int fem_test_fresh(const fem_stats *st) {
  return fem_test_amg() ? st->amg_setups : st->factorizations;
}
static inline int fem_test_analyses_per_pattern(void) { return fem_test_amg() ? 0 : 1; }
static inline int fem_test_linear_iterations(void) { return fem_test_amg() ? 4 : 2; }
static inline double fem_test_exact_tol_k(void) { return fem_test_amg() ? 1e-8 : 1e-9; }

/* Steady solve from a uniform guess; asserts convergence and the energy balance (1e-8). */
static inline fem_stats fem_test_solve(fem_problem *p, const mesh *m, double t0, double *T,
                                const char *what) {
  hb_error err;
  fem_stats st;
  fem_steady_opts o = {.method = fem_test_amg() ? FEM_METHOD_AMG : FEM_METHOD_DIRECT};
  for (hb_int i = 0; i < mesh_num_nodes(m); i++) T[i] = t0;
  CHECK_OK(fem_solve_steady(p, &o, T, &st, &err), &err);
  if (o.method == FEM_METHOD_AMG) fem_test_agrees_with_direct(p, m, t0, T, what);
  printf("     %s: %d iterations, %d factorisations, %d pcg, |R|/P %.2e, max|dT| %.2e K, "
         "in %.6g W, out %.6g W\n",
         what, st.iterations, st.factorizations, st.pcg_iterations, st.residual_rel,
         st.update_k, st.power_in_w, st.power_out_w);
  CHECK(st.converged, "%s: converged", what);
  char label[160];
  snprintf(label, sizeof label, "%s: energy imbalance (relative)", what);
  CHECK_NEAR(st.imbalance_rel, 0, 1e-8, label);
  return st;
}

static inline void fem_test_error(int rc, const hb_error *err, const char *needle) {
  int ok = rc < 0 && strstr(err->msg, needle) != NULL;
  printf("%s error contains '%s': %s\n", ok ? "ok  " : "FAIL", needle,
         rc < 0 ? err->msg : "(no error)");
  CHECK(ok, "expected an error containing '%s'", needle);
}

/* The 8 node ids (VTK_HEXAHEDRON order) of cell (i, j, k) of a structured grid of
 * (nx+1) x (ny+1) x (nz+1) nodes numbered x fastest, starting at base. */
static inline void fem_test_grid_cell(hb_int base, int nx, int ny, int i, int j, int k,
                                      hb_int n[8]) {
  static const int d[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                              {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int a = 0; a < 8; a++)
    n[a] = base + ((hb_int)(k + d[a][2]) * (ny + 1) + (j + d[a][1])) * (nx + 1) + (i + d[a][0]);
}

/* A structured grid of nx*ny*nz cells added to m (the one builder of the tests' grids):
 * node (i, j, k) at point(i, j, k, ctx, x), called in storage order (x fastest, so a
 * generator inside point() is deterministic); cell (i, j, k) in part(i, j, k, ctx), or in
 * part0 when part is NULL; the cell faces on the grid's six sides (xmin, xmax, ymin, ymax,
 * zmin, zmax = local faces 0..5) in the surfaces faces[0..5] when faces is not NULL (a NULL
 * entry: none). Returns the id of node (0, 0, 0); every call is checked. */
typedef void (*fem_test_point_fn)(int i, int j, int k, void *ctx, double x[3]);
typedef int (*fem_test_part_fn)(int i, int j, int k, void *ctx);
static inline hb_int fem_test_grid(mesh *m, int nx, int ny, int nz, fem_test_point_fn point,
                                   fem_test_part_fn part, int part0,
                                   const char *const faces[6], void *ctx) {
  hb_error err;
  hb_int base = mesh_num_nodes(m);
  for (int k = 0; k <= nz; k++)
    for (int j = 0; j <= ny; j++)
      for (int i = 0; i <= nx; i++) {
        double x[3];
        point(i, j, k, ctx, x);
        CHECK_OK(mesh_add_node(m, x, NULL, &err), &err);
      }
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        hb_int n[8], c;
        fem_test_grid_cell(base, nx, ny, i, j, k, n);
        CHECK_OK(mesh_add_cell(m, part ? part(i, j, k, ctx) : part0, n, &c, &err), &err);
        int on[6] = {i == 0, i == nx - 1, j == 0, j == ny - 1, k == 0, k == nz - 1};
        for (int f = 0; f < 6 && faces; f++)
          if (on[f] && faces[f]) CHECK_OK(mesh_add_surface_face(m, faces[f], c, f, &err), &err);
      }
  return base;
}

/* Order of convergence between two errors at sizes h1 > h2. */
static inline double fem_test_order(double e1, double e2, double h1, double h2) {
  return log(e1 / e2) / log(h1 / h2);
}
#endif
