/* fem: radiation-cooled slab in a 3-D block — flux q in at x = 0, radiation
 * eps sigma (T^4 - T_amb^4) (and in a second case also a film h (T - T_s)) at x = L, the
 * other faces adiabatic. Exact: the heat flow is q everywhere, so T(L) is the root of
 *   q = eps sigma (T_L^4 - T_amb^4) + h (T_L - T_s)          (h = 0 in the first case)
 * (found here with GSL's Brent solver to 1e-12 K) and T(x) = T_L + q (L - x) / k, linear:
 * trilinear elements reproduce it and the radiating face is isothermal, so the 2x2 Gauss
 * face integral of T^4 is exact too. Tolerances: every node within 1e-6 K of the exact T;
 * Newton converged (from 300 K) in 3..12 iterations; energy balance < 1e-8
 * (fem_test_solve); fem_load_power of the radiation bc = -eps sigma (T_L^4 - T_amb^4) A
 * (= -q A without a film) and of the film = -h (T_L - T_s) A, both to 1e-9 relative. */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>
#include <math.h>
#include <stdlib.h>

#include "fem_testutil.h"

static const double L = 0.1, LY = 0.03, LZ = 0.02, K = 15.0, Q = 2e4, EPS = 0.8,
                    TAMB = 300.0;

typedef struct slab {
  double h, ts; /* film (h = 0: none) */
} slab;

static double balance(double t, void *ctx) {
  const slab *s = ctx;
  return EPS * HB_STEFAN_BOLTZMANN * (pow(t, 4) - pow(TAMB, 4)) + s->h * (t - s->ts) - Q;
}

/* T_L by Brent on [min(T_amb, T_s), 5000 K]: balance < 0 at the left end, > 0 at the right. */
static double surface_temperature(slab *s) {
  gsl_function F = {balance, s};
  gsl_root_fsolver *solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  double lo = s->h > 0 ? fmin(TAMB, s->ts) : TAMB, hi = 5000.0, root = NAN;
  gsl_root_fsolver_set(solver, &F, lo, hi);
  int status = GSL_CONTINUE;
  for (int it = 0; it < 200 && status == GSL_CONTINUE; it++) {
    gsl_root_fsolver_iterate(solver);
    root = gsl_root_fsolver_root(solver);
    lo = gsl_root_fsolver_x_lower(solver);
    hi = gsl_root_fsolver_x_upper(solver);
    status = gsl_root_test_interval(lo, hi, 1e-12, 0);
  }
  gsl_root_fsolver_free(solver);
  CHECK(status == GSL_SUCCESS, "Brent converged on T_L");
  return root;
}

static void run(int nx, int ny, int nz, slab s, const char *what) {
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(nx, ny, nz, L, LY, LZ, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {K, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  int xmax = mesh_find_surface(m, "xmax");
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), Q, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_radiation(p, xmax, EPS, TAMB, &err), &err);
  if (s.h > 0) CHECK_OK(fem_add_film(p, xmax, s.h, s.ts, NULL, NULL, &err), &err);

  double tl = surface_temperature(&s);
  printf("     %s: T(L) = %.12g K (Brent), T(0) = %.12g K\n", what, tl, tl + Q * L / K);
  hb_int n = mesh_num_nodes(m);
  double *T = calloc((size_t)n, sizeof *T);
  fem_stats st = fem_test_solve(p, m, 300.0, T, what);
  char label[160];
  int it_ok = st.iterations >= 3 && st.iterations <= 12;
  printf("%s %s: %d Newton iterations (want 3..12; nonlinear), %d line-search cuts\n",
         it_ok ? "ok  " : "FAIL", what, st.iterations, st.line_search_cuts);
  CHECK(it_ok, "%s: %d iterations not in 3..12", what, st.iterations);

  const double *x = mesh_coords(m);
  double emax = 0;
  for (hb_int i = 0; i < n; i++) emax = fmax(emax, fabs(T[i] - (tl + Q * (L - x[3 * i]) / K)));
  snprintf(label, sizeof label, "%s: max nodal error (K)", what);
  CHECK_NEAR(emax, 0, 1e-6, label);

  double area = LY * LZ, prad = -EPS * HB_STEFAN_BOLTZMANN * (pow(tl, 4) - pow(TAMB, 4)) * area;
  const char *name, *kind;
  double pw = fem_load_power(p, 1, T, &name, &kind);
  CHECK(strcmp(name, "xmax") == 0 && strcmp(kind, "radiation") == 0,
        "bc 1 is radiation on xmax");
  snprintf(label, sizeof label, "%s: fem_load_power(radiation) (W)", what);
  CHECK_NEAR(pw, prad, 1e-9 * Q * area, label);
  if (s.h > 0) {
    double pf = fem_load_power(p, 2, T, &name, &kind);
    CHECK(strcmp(kind, "film") == 0, "bc 2 is the film");
    snprintf(label, sizeof label, "%s: fem_load_power(film) = -h (T_L - T_s) A (W)", what);
    CHECK_NEAR(pf, -s.h * (tl - s.ts) * area, 1e-9 * Q * area, label);
    snprintf(label, sizeof label, "%s: radiation + film power = -q A (W)", what);
    CHECK_NEAR(pw + pf, -Q * area, 1e-9 * Q * area, label);
  } else {
    snprintf(label, sizeof label, "%s: fem_load_power(radiation) = -q A (W)", what);
    CHECK_NEAR(pw, -Q * area, 1e-9 * Q * area, label);
  }
  snprintf(label, sizeof label, "%s: stats radiation_w (W)", what);
  CHECK_NEAR(st.radiation_w, -prad, 1e-9 * Q * area, label);
  free(T);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
}

int main(void) {
  gsl_set_error_handler_off();
  run(10, 3, 2, (slab){0, 0}, "radiation only, 10x3x2 block");
  run(7, 2, 3, (slab){25.0, 290.0}, "radiation + film, 7x2x3 block");
  return test_summary();
}
