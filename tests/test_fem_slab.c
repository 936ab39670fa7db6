/* fem: 1-D slab in a 3-D block — flux q in at x = 0, film h (T - T_s) at x = L, the other
 * faces adiabatic. Exact: T(x) = T_s + q/h + q (L - x)/k, linear, so trilinear elements
 * reproduce it to rounding on any mesh whose boundary planes stay planar: a uniform block
 * and a block with perturbed interior nodes. Linear: one factorisation, <= 2 iterations. */
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double L = 0.2, LY = 0.05, LZ = 0.04, K = 45.0, Q = 5e4, H = 120.0, TS = 300.0;

static double exact(double x) { return TS + Q / H + Q * (L - x) / K; }

/* Block nx x ny x nz whose interior nodes are moved by up to 30% of a cell in each
 * direction (boundary nodes only within their planes); surfaces xmin, xmax. */
typedef struct {
  int n[3];
  unsigned s; /* the jitter's linear congruential generator */
} jitter_grid;

static void jitter_point(int i, int j, int k, void *ctx, double x[3]) {
  jitter_grid *g = ctx;
  double d[3];
  for (int c = 0; c < 3; c++) {
    g->s = g->s * 1103515245u + 12345u;
    d[c] = 0.3 * (((g->s >> 8) & 0xffff) / 65535.0 - 0.5) * 2;
  }
  x[0] = L * (i + (i > 0 && i < g->n[0] ? d[0] : 0)) / g->n[0];
  x[1] = LY * (j + (j > 0 && j < g->n[1] ? d[1] : 0)) / g->n[1];
  x[2] = LZ * (k + (k > 0 && k < g->n[2] ? d[2] : 0)) / g->n[2];
}

static mesh *distorted_block(int nx, int ny, int nz) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_create(&m, &err), &err);
  int part = mesh_add_part(m, "slab", &err);
  CHECK_OK(part, &err);
  static const char *const faces[6] = {"xmin", "xmax", NULL, NULL, NULL, NULL};
  jitter_grid g = {{nx, ny, nz}, 12345};
  fem_test_grid(m, nx, ny, nz, jitter_point, NULL, part, faces, &g);
  return m;
}

static void run(mesh *m, const char *what) {
  hb_error err;
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {K, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), Q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), H, TS, NULL, NULL, &err), &err);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 293.15, T, what);
  const double *x = mesh_coords(m);
  double emax = 0;
  for (hb_int i = 0; i < n; i++) emax = fmax(emax, fabs(T[i] - exact(x[3 * i])));
  char label[128];
  snprintf(label, sizeof label, "%s: max nodal error (K)", what);
  CHECK_NEAR(emax, 0, fem_test_exact_tol_k(), label);
  snprintf(label, sizeof label, "%s: factorisations (AMG: hierarchies)", what);
  CHECK_NEAR(fem_test_fresh(&st), 1, 0, label);
  CHECK(st.iterations >= 1 && st.iterations <= fem_test_linear_iterations(),
        "%s: %d iterations (1-%d)", what, st.iterations, fem_test_linear_iterations());
  double area = LY * LZ;
  snprintf(label, sizeof label, "%s: flux power q A (W)", what);
  CHECK_NEAR(st.flux_w, Q * area, 1e-9 * Q * area, label);
  snprintf(label, sizeof label, "%s: film power (W)", what);
  CHECK_NEAR(st.film_w, Q * area, 1e-8 * Q * area, label);
  const char *name, *kind;
  double pw = fem_load_power(p, 1, T, &name, &kind);
  CHECK(strcmp(name, "xmax") == 0 && strcmp(kind, "film") == 0, "bc 1 is film on xmax");
  snprintf(label, sizeof label, "%s: fem_load_power(film) = -q A", what);
  CHECK_NEAR(pw, -Q * area, 1e-8 * Q * area, label);
  double *flux = calloc((size_t)mesh_num_cells(m), sizeof *flux);
  CHECK_OK(fem_cell_flux(p, T, flux, &err), &err);
  double fmaxerr = 0;
  for (hb_int c = 0; c < mesh_num_cells(m); c++) fmaxerr = fmax(fmaxerr, fabs(flux[c] - Q));
  snprintf(label, sizeof label, "%s: cell flux |k grad T| = q (W/m2)", what);
  CHECK_NEAR(fmaxerr, 0, 1e-10 * Q, label);
  free(flux);
  free(T);
  fem_problem_destroy(&p);
  fem_problem_destroy(&p); /* destroy twice: the handle is NULL now */
}

int main(void) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(8, 3, 2, L, LY, LZ, &m, &err), &err);
  run(m, "uniform 8x3x2 block");
  mesh_destroy(&m);
  m = distorted_block(9, 4, 3);
  CHECK_OK(mesh_check(m, &err), &err);
  run(m, "distorted 9x4x3 block");
  mesh_destroy(&m);
  return test_summary();
}
