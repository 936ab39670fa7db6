/* fem transient: cross-check with CalculiX 2.20 on the same block mesh. A 0.12 x 0.05 x
 * 0.04 m steel block (12 x 5 x 4 DC3D8 cells) at 300 K gets at t = 0 a flux of 2e4 W/m2 into
 * xmin, a volumetric source of 2e5 W/m3, a film (50 W/m2K to 300 K) on xmax and radiation
 * (0.7 to 290 K) on ymax; hotbox integrates to 600 s with IDA (rtol 1e-8), ccx with
 * *HEAT TRANSFER, DIRECT (fixed increments, implicit Euler: first order in dt) from the deck
 * fem_write_ccx_opts writes. ccx's time error is removed by Richardson extrapolation of two
 * runs, dt = 4 s and 2 s: T_ccx = 2 T(2 s) - T(4 s) (second order); the raw dt = 2 s run is
 * printed too. Tolerance: max |T_hotbox - T_ccx| <= 0.05 K at every node at 600 s (the .dat
 * table has 7 significant digits, ~5e-5 K). Skipped (exit 77, reported as skipped) without ccx on PATH. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ccx_dat.h"
#include "fem_testutil.h"

static const double T_END = 600;

static int run_ccx(const fem_problem *p, const char *dir, const char *name, double dt,
                   double *Tc, hb_int n) {
  hb_error err;
  char job[512], dat[600];
  snprintf(job, sizeof job, "%s/%s.inp", dir, name);
  fem_ccx_opts o = {.t_init_k = 300, .time_end_s = T_END, .time_step_s = dt};
  CHECK_OK(fem_write_ccx_opts(p, job, &o, &err), &err);
  int rc = ccx_run_job(dir, name);
  printf("%s `ccx -i %s` (dt %g s) exit status %d\n", rc == 0 ? "ok  " : "FAIL", name, dt, rc);
  CHECK(rc == 0, "ccx ran");
  snprintf(dat, sizeof dat, "%s/%s.dat", dir, name);
  hb_int got = ccx_read_dat(dat, Tc, n);
  CHECK_NEAR((double)got, (double)n, 0, "nodes read from the .dat");
  return rc;
}

int main(void) {
  char dir[] = "/tmp/hotbox_test_tccx_XXXXXX";
  int begun = ccx_test_begin(dir);
  if (begun <= 0) return begun < 0 ? 1 : CCX_SKIP;
  hb_error err;
  mesh *m = NULL;
  CHECK_OK(mesh_block(12, 5, 4, 0.12, 0.05, 0.04, &m, &err), &err);
  fem_problem *p = NULL;
  CHECK_OK(fem_problem_create(m, &p, &err), &err);
  fem_material mat = {45.0, 0, NULL, NULL, 7800, 460};
  CHECK_OK(fem_set_material(p, 0, &mat, &err), &err);
  CHECK_OK(fem_add_flux(p, mesh_find_surface(m, "xmin"), 2e4, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_source(p, 0, 2e5, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_film(p, mesh_find_surface(m, "xmax"), 50, 300, NULL, NULL, &err), &err);
  CHECK_OK(fem_add_radiation(p, mesh_find_surface(m, "ymax"), 0.7, 290, &err), &err);
  hb_int n = fem_num_dofs(p);
  double *T = calloc((size_t)n, sizeof *T), *T1 = calloc((size_t)n, sizeof *T1);
  double *T2 = calloc((size_t)n, sizeof *T2);
  for (hb_int i = 0; i < n; i++) T[i] = 300;
  fem_transient_opts o = {.rtol = 1e-8, .atol_k = 1e-8};
  fem_transient *tr = NULL;
  CHECK_OK(fem_transient_create(p, &o, 0, T, &tr, &err), &err);
  CHECK_OK(fem_transient_advance(tr, T_END, &err), &err);
  const double *Th = fem_transient_temp(tr);
  run_ccx(p, dir, "tjob4", 4.0, T2, n);
  run_ccx(p, dir, "tjob2", 2.0, T1, n);
  double draw = 0, dext = 0, tmin = 1e9, tmax = 0;
  for (hb_int i = 0; i < n; i++) {
    double d1 = fabs(Th[i] - T1[i]), de = fabs(Th[i] - (2 * T1[i] - T2[i]));
    if (!(d1 <= draw)) draw = d1;
    if (!(de <= dext)) dext = de;
    tmin = fmin(tmin, Th[i]);
    tmax = fmax(tmax, Th[i]);
  }
  printf("     hotbox T(600 s) in %.4f..%.4f K; max |hotbox - ccx(dt 2 s)| %.4f K\n", tmin,
         tmax, draw);
  CHECK_NEAR(dext, 0, 0.05, "max |T_hotbox - T_ccx, extrapolated| at 600 s (K)");
  fem_transient_destroy(&tr);
  free(T);
  free(T1);
  free(T2);
  fem_problem_destroy(&p);
  mesh_destroy(&m);
  return ccx_test_end(dir, test_summary());
}
